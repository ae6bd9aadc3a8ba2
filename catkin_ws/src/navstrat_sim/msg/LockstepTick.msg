# timing lockstep only: simu_fastsim announces a tick on /simu_fastsim/lockstep/tick (latched) after every
# 3 steps and after every teleport, with what it senses then, all in one message so that a node gets it whole.
# It takes no step until the gating has answered this tick on /simu_fastsim/lockstep/speeds.
uint32 tick           # 0, 1, 2, ...: every announcement has the next number (a teleport's too)
uint32 step           # the steps taken so far: the tick's sim time is step / 30 s
time stamp            # that sim time, as /clock says it
float32[] ranges      # the laser scan, as on /simu_fastsim/laser_scan
int16[] radars        # the goal radar, as on /simu_fastsim/radars
bool left_bumper      # true if any step since the previous announcement touched on this side
bool right_bumper
float64 x             # the robot's pose, as on /simu_fastsim/odom
float64 y
float64 theta
