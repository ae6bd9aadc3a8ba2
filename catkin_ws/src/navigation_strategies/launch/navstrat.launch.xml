<launch>
  <!-- Shared by every gating launch file: the sim, both strategies, the gating node, a bag recorder (and the
       live view with rviz:=true). Ends by itself after nb_trials (the gating node is required; so is the
       simulator, in sim.launch: if it dies, roslaunch stops everything and the completed trials are written,
       the bag closed). The strategy nodes and the recorder are respawned if they die. Every argument is given
       by the including file (qlearning.launch, ...: their defaults are the run defaults). -->
  <arg name="gating_type"/>
  <arg name="nb_trials"/>
  <arg name="alpha"/>
  <arg name="beta"/>
  <arg name="gamma"/>
  <arg name="seed"/>
  <arg name="output_dir"/>
  <arg name="real_time_factor"/>
  <arg name="record"/>
  <arg name="world"/>
  <arg name="max_trial_duration"/>
  <arg name="gui"/>
  <arg name="rviz"/>
  <arg name="timing"/>
  <arg name="bump_reward"/>
  <arg name="wall_follower"/>
  <arg name="start_heading"/>
  <arg name="terminal"/>
  <arg name="reward"/>
  <arg name="goal_radius"/>
  <arg name="start"/>
  <arg name="bumper_reading"/>
  <arg name="choice_timer"/>
  <arg name="side_beams"/>
  <arg name="wall_rules"/>
  <arg name="guidance_rules"/>
  <arg name="profile"/>

  <!-- First, before roslaunch starts anything: a misspelled argument, a bad value, a world or an output directory
       that cannot be used, or a run going on this ROS master stop the launch here, in one line
       (nodes/launch_check.py). -->
  <param name="launch_check" command="$(find navigation_strategies)/scripts/launch_check $(arg gating_type).launch
         'nb_trials:=$(arg nb_trials)' 'alpha:=$(arg alpha)' 'beta:=$(arg beta)' 'gamma:=$(arg gamma)' 'seed:=$(arg seed)' 'output_dir:=$(arg output_dir)' 'real_time_factor:=$(arg real_time_factor)' 'record:=$(arg record)' 'world:=$(arg world)' 'max_trial_duration:=$(arg max_trial_duration)' 'gui:=$(arg gui)' 'rviz:=$(arg rviz)' 'timing:=$(arg timing)' 'bump_reward:=$(arg bump_reward)' 'wall_follower:=$(arg wall_follower)' 'start_heading:=$(arg start_heading)' 'terminal:=$(arg terminal)' 'reward:=$(arg reward)' 'bumper_reading:=$(arg bumper_reading)' 'choice_timer:=$(arg choice_timer)' 'side_beams:=$(arg side_beams)' 'wall_rules:=$(arg wall_rules)' 'guidance_rules:=$(arg guidance_rules)' 'goal_radius:=$(arg goal_radius)' 'start:=$(arg start)' 'profile:=$(arg profile)'"/>

  <param name="/use_sim_time" value="true"/>
  <include file="$(find navstrat_sim)/launch/sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="timing" value="$(arg timing)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
  <!-- pybullet's window alone: the viz node colours its trail by strategy -->
  <include if="$(eval arg('gui') and not arg('rviz'))" file="$(find navigation_strategies)/launch/rviz.launch.xml">
    <arg name="rviz" value="false"/>
    <arg name="world" value="$(arg world)"/>
  </include>

  <group ns="navigation_strategies">
    <node pkg="navigation_strategies" type="wall_follower" name="wall_follower" output="log"
          respawn="true" respawn_delay="1">
      <param name="wall_follower" value="$(arg wall_follower)"/>
      <param name="side_beams" value="$(arg side_beams)"/>
      <param name="wall_rules" value="$(arg wall_rules)"/>
      <param name="bumper_reading" value="$(arg bumper_reading)"/>
      <param name="profile" value="$(arg profile)"/>
      <param name="timing" value="$(arg timing)"/>
    </node>
    <node pkg="navigation_strategies" type="radar_guidance" name="radar_guidance" output="log"
          respawn="true" respawn_delay="1">
      <param name="guidance_rules" value="$(arg guidance_rules)"/>
      <param name="bumper_reading" value="$(arg bumper_reading)"/>
      <param name="profile" value="$(arg profile)"/>
      <param name="timing" value="$(arg timing)"/>
    </node>
    <node pkg="navigation_strategies" type="strategy_gating" name="strategy_gating" output="screen" required="true">
      <param name="gating_type" value="$(arg gating_type)"/>
      <param name="nb_trials" value="$(arg nb_trials)"/>
      <param name="alpha" value="$(arg alpha)"/>
      <param name="beta" value="$(arg beta)"/>
      <param name="gamma" value="$(arg gamma)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="output_dir" value="$(arg output_dir)"/>
      <param name="world" value="$(arg world)"/>
      <param name="max_trial_duration" value="$(arg max_trial_duration)"/>
      <param name="goal_radius" value="$(arg goal_radius)"/>
      <param name="start" type="str" value="$(arg start)"/>
      <param name="bump_reward" value="$(arg bump_reward)"/>
      <param name="wall_follower" value="$(arg wall_follower)"/>
      <param name="start_heading" value="$(arg start_heading)"/>
      <param name="terminal" value="$(arg terminal)"/>
      <param name="reward" value="$(arg reward)"/>
      <param name="bumper_reading" value="$(arg bumper_reading)"/>
      <param name="choice_timer" value="$(arg choice_timer)"/>
      <param name="side_beams" value="$(arg side_beams)"/>
      <param name="wall_rules" value="$(arg wall_rules)"/>
      <param name="guidance_rules" value="$(arg guidance_rules)"/>
      <param name="profile" value="$(arg profile)"/>
      <param name="timing" value="$(arg timing)"/>
      <param name="wait_for_recorder" value="$(arg record)"/>
    </node>
    <node if="$(arg record)" pkg="navigation_strategies" type="bag_recorder" name="bag_recorder" output="screen"
          respawn="true" respawn_delay="1">
      <param name="output_dir" value="$(arg output_dir)"/>
    </node>
  </group>
</launch>
