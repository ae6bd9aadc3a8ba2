# A node looping on sim time reports each tick as it goes to sleep, so that
# simu_fastsim does not step past a tick the node has not finished
# (navstrat_sim/tick_barrier.py). Published on /simu_fastsim/tick_done.
string node         # the reporting node's name
time tick           # the /clock time at which it did the tick just finished
time next_tick      # it sleeps until /clock reaches this; 0: it left its loop, do not wait for it
string[] published  # the simulator's input topics it published during the tick
