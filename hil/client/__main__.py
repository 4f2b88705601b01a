"""python -m hil.client run SCRIPT.yaml | send REQUEST [name=value ...] | status

Exit codes: 0 success, 1 an expectation/request failed (report printed), 2 usage or script error.
"""
from __future__ import annotations

import argparse
import math
import sys


def _parse_assignments(items: list[str]) -> dict:
    out = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"expected name=value, got {item!r}")
        k, v = item.split("=", 1)
        if "," in v:
            out[k] = [float(x) for x in v.split(",")]
        else:
            try:
                out[k] = float(v)
            except ValueError:
                out[k] = v
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.client", description="panohead scripted DDS client")
    ap.add_argument("--domain", type=int, default=None, help="DDS domain id (default: script's, else 0)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="run a YAML script of requests and expectations")
    run.add_argument("script")
    send = sub.add_parser("send", help="send one request and print the reply",
                          epilog="examples: send enable | send gaze_target azimuth_rad=0.3 elevation_rad=0.1 | "
                                 "send joint_target position_rad=0.1,0,0 | send set_parameters k_roll=0.5 | "
                                 "send get_parameters")
    send.add_argument("request", help="request name (enable, home, gaze_target, ...) or a raw kind number")
    send.add_argument("fields", nargs="*", help="name=value (gaze/joint fields; for *_parameters: parameter names/values)")
    send.add_argument("--timeout-s", type=float, default=2.0)
    send.add_argument("--no-take-control", action="store_true",
                      help="do not take control first (motion requests then get REJECTED_STATE or BUSY)")
    sub.add_parser("status", help="print the server's status and one joint state")
    args = ap.parse_args(argv)

    try:
        from hil.client import script as S
        from hil.client.client import KIND_NAMES, REQUEST_KINDS, Client, RequestTimeout
    except ImportError as e:
        print(f"hil.client: {e}", file=sys.stderr)
        return 2

    if args.cmd == "run":
        try:
            report = S.run_file(args.script, args.domain)
        except (S.ScriptError, OSError) as e:
            print(f"hil.client: script error: {e}", file=sys.stderr)
            return 2
        print(report.text())
        return 0 if report.ok else 1

    domain = args.domain or 0
    with Client(domain) as c:
        if not c.wait_for_server(10.0):
            print(f"hil.client: no panohead server on domain {domain}", file=sys.stderr)
            return 1
        if args.cmd == "status":
            c.wait_until(lambda cl: cl.joint_state, 1.0)
            print(c.status)
            print(c.joint_state)
            return 0
        try:
            kind = int(args.request) if args.request.isdigit() else REQUEST_KINDS[args.request]
        except KeyError:
            print(f"hil.client: unknown request {args.request!r} (known: {', '.join(sorted(REQUEST_KINDS))})", file=sys.stderr)
            return 2
        try:
            fields = _parse_assignments(args.fields)
            if kind in (REQUEST_KINDS["get_parameters"], REQUEST_KINDS["set_parameters"]):
                names = [k for k, v in fields.items()]
                fields = {"parameters": ({k: v for k, v in fields.items()} if kind == REQUEST_KINDS["set_parameters"]
                                         else names)}
            kw = S._build_request_args("send", args.request, fields)
        except (ValueError, S.ScriptError, TypeError) as e:
            print(f"hil.client: {e}", file=sys.stderr)
            return 2
        from hil.client.client import REQUEST_KINDS as RK
        motion = {RK[n] for n in ("enable", "home", "reset_fault", "gaze_target", "joint_target", "set_parameters")}
        try:
            if kind in motion and not args.no_take_control:
                r = c.request(RK["take_control"], timeout_s=args.timeout_s)
                print(f"take_control: {r.code.name} {r.message}")
                if r.code.name != "OK":
                    return 1
            r = c.request(kind, timeout_s=args.timeout_s, **kw)
        except RequestTimeout as e:
            print(f"hil.client: {e}", file=sys.stderr)
            return 1
        print(f"{KIND_NAMES.get(kind, kind)}: {r.code.name} '{r.message}' mode={r.mode.name}")
        for p in r.parameters:
            print(f"  {p.name} = {p.value:g}  [{p.min:g}, {p.max:g}]" if math.isfinite(p.value) else f"  {p.name} = {p.value}")
        return 0 if r.code.name == "OK" else 1


if __name__ == "__main__":
    sys.exit(main())
