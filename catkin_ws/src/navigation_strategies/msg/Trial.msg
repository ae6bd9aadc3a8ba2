# Published once when a trial ends.
uint32 trial          # 1-based
float64 duration      # s of (sim) time from trial start to its end
uint32 bumps          # ticks at which a bumper read true during the trial
bool timed_out        # ended by max_trial_duration, not by the goal
uint32 stalls         # stall episodes (no progress for several seconds without contact)
time start            # (sim) time the trial began (bags older than these fields: analysed by bag time)
time end              # (sim) time of its last tick
