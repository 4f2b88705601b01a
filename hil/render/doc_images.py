"""Regenerate docs/images/render/: one frame of every scenario, both cameras, rendered at the
rig's full 2560x1920 and downscaled to 640x480 (python -m hil.render.doc_images)."""
from __future__ import annotations

import sys
from pathlib import Path

from PIL import Image

from .renderer import OUT_NAMES, StereoRenderer
from .scene import load_scenario

REPO = Path(__file__).resolve().parents[2]
# The instant shown for each scenario: when its defining event is visible.
FRAMES = {"case1_nearer_mover": 17, "case2_near_mover_far_others": 9, "case3_two_people_taking_turns": 4,
          "near_static_far_mover": 10, "lighting_change": 21, "head_moves_static_scene": 9,
          "head_and_person_move": 20}


def main() -> int:
    out = REPO / "docs" / "images" / "render"
    out.mkdir(parents=True, exist_ok=True)
    renderer = None
    for path in sorted((REPO / "hil" / "scenarios").glob("[!_]*.yaml")):
        sc = load_scenario(path)
        renderer = renderer or StereoRenderer(sc.rig)
        frame = renderer.render_frame(sc, FRAMES.get(sc.name, sc.frames // 2))
        for cam, img in frame.images.items():
            small = Image.fromarray(img).resize((640, 480), Image.LANCZOS)
            # A 256-colour palette keeps each example near 60 KB (vs ~370 KB of noisy RGB).
            small.quantize(256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE).save(
                out / f"{sc.name}_{OUT_NAMES[cam]}.png", optimize=True)
        print(f"{sc.name}: frame {frame.index} (t = {frame.stamp_s:.2f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
