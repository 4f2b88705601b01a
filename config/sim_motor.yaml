# sim_motor configuration (SPEC §6, §7). Every key documented with its range; unknown keys are rejected.
plant:
  period_us: 1000        # [100, 10000] plant step (must equal the controller period in lockstep)
