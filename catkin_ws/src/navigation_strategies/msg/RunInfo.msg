# Latched, published once at start.
string run_id         # names the output files, e.g. 20261212-093000
string gating_type
float64 alpha
float64 beta
float64 gamma
uint32 nb_trials
int64 seed
# variants (docs/topics.md); readers accept bags without them
string bump_reward
string wall_follower
string start_heading
string terminal
string reward
float64 goal_radius
string start          # X,Y: where the trials after the first started ('': the world's; bags without it: '')
float64 max_trial_duration
string world
string timing         # ros | lockstep: how the ticks were timed (bags without it: ros)
# the original system's mechanisms, each a variant (docs/fidelity.md); bags without them: the defaults
string bumper_reading
string choice_timer
string side_beams
string wall_rules
string guidance_rules
