<launch>
  <!-- Shared by every gating launch file: the sim, both strategies, the gating node, a bag recorder.
       Ends by itself after nb_trials (the gating node is required). -->
  <arg name="gating_type"/>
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

  <param name="/use_sim_time" value="true"/>
  <include file="$(find navstrat_sim)/launch/sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="gui" value="$(arg gui)"/>
  </include>

  <group ns="navigation_strategies">
    <node pkg="navigation_strategies" type="wall_follower" name="wall_follower" output="log">
      <param name="wall_follower" value="$(arg wall_follower)"/>
    </node>
    <node pkg="navigation_strategies" type="radar_guidance" name="radar_guidance" output="log"/>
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
      <param name="bump_reward" value="$(arg bump_reward)"/>
      <param name="wall_follower" value="$(arg wall_follower)"/>
      <param name="start_heading" value="$(arg start_heading)"/>
      <param name="terminal" value="$(arg terminal)"/>
      <param name="reward" value="$(arg reward)"/>
      <param name="wait_for_recorder" value="$(arg record)"/>
    </node>
    <node if="$(arg record)" pkg="navigation_strategies" type="bag_recorder" name="bag_recorder" output="screen">
      <param name="output_dir" value="$(arg output_dir)"/>
    </node>
  </group>
</launch>
