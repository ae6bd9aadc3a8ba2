<launch>
  <!-- randomPersist gating: roslaunch navigation_strategies randomPersist.launch [nb_trials:=N real_time_factor:=F ...]
       Arguments: see navstrat.launch.xml. -->
  <arg name="nb_trials" default="50"/>
  <arg name="alpha" default="0.4"/>
  <arg name="beta" default="8.0"/>
  <arg name="gamma" default="0.9"/>
  <arg name="seed" default="0"/>
  <arg name="output_dir" default="$(optenv PWD .)/results"/>
  <arg name="real_time_factor" default="20"/>
  <arg name="record" default="true"/>
  <arg name="world" default="$(find navstrat_sim)/worlds/entonnoir.yaml"/>
  <arg name="max_trial_duration" default="600"/>
  <arg name="gui" default="false"/>
  <arg name="bump_reward" default="tick"/>
  <arg name="wall_follower" default="original"/>
  <arg name="start_heading" default="uniform"/>
  <arg name="terminal" default="tutorial"/>
  <arg name="reward" default="tutorial"/>
  <arg name="goal_radius" default="30"/>
  <include file="$(find navigation_strategies)/launch/navstrat.launch.xml" pass_all_args="true">
    <arg name="gating_type" value="randomPersist"/>
  </include>
</launch>
