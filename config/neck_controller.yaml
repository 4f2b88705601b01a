# neck_controller configuration (SPEC §4, §7). Every key documented with its range; unknown keys are rejected.
control:
  period_us: 1000        # [100, 10000] control period (1 kHz default)
  clock: realtime        # realtime | lockstep (SPEC §7)
can:
  interface: vcan0       # SocketCAN interface of the drives
dds:
  domain_id: 0           # [0, 232] Cyclone DDS domain
