"""`vdcgen tune`: the controller's tunables chosen for the sampled loop's stability margin (docs/tune.md)."""
