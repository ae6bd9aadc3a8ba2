# timing lockstep only: wheel speeds (world units per step) computed at a lockstep tick: the gating's answer on
# /simu_fastsim/lockstep/speeds (they drive the next 3 steps), and each strategy's on
# /navigation_strategies/lockstep/channel0, channel1.
uint32 tick           # the LockstepTick answered
float32 speed_left
float32 speed_right
