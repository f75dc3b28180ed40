"""prctl.mpc: roll-prevention controllers and closed loops (see the issue tracker for status)."""
