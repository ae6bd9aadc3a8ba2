"""The tick engine: simulator, strategies and gating wired in one process, with the ROS graph's timing.

What experiments, sweeps, the study, the Gymnasium environments, the CLIs and
the benchmarks run. Below ``experiments/`` and ``envs/``; imports ``core``
and the simulator package only (no ``io``, no rospy, no matplotlib).

===================  ==========================================================================
:mod:`.timing`       the timing models (``ros``, ``lockstep``): where each tick falls, which data it reads
:mod:`.run`          :class:`~.run.HeadlessRun`: one run, tick by tick; its :class:`~.run.RunResult`;
                     :class:`~.run.HeadlessBatch`: K runs together, one ray batch per tick
===================  ==========================================================================
"""
