# The default reaching task: the textbook's two-link arm, position goals, torque control.
# Only what differs from the constructor's defaults is written here (the constructor is the
# one source of defaults; see `ReachEnv`'s docstring).
id: armgym/Reach-v0
kwargs: {}
