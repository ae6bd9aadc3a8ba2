<launch>
  <!-- The simulator and the two strategies, without our gating: for a gating (or strategy) node of your own,
       e.g. the original practical's strategy_gating.py, started beside it:
         roslaunch navigation_strategies sim_and_strategies.launch
         python3 strategy_gating.py 2 qlearning
       Topics: /simu_fastsim/* (sensors in, speed_left / speed_right out, service teleport) and
       /navigation_strategies/channel0 (wall follower), channel1 (guidance). Sim time is on (/clock). -->
  <arg name="world" default="$(find navstrat_sim)/worlds/entonnoir.yaml"/>  <!-- world file -->
  <arg name="real_time_factor" default="1"/>                              <!-- simulated s per wall s -->
  <arg name="gui" default="false"/>                                       <!-- pybullet's window -->
  <arg name="wall_follower" default="original"/>                          <!-- original | fixed -->
  <arg name="start_wall_follower" default="true"/>  <!-- false: your own node publishes channel0 -->
  <arg name="start_guidance" default="true"/>       <!-- false: your own node publishes channel1 -->

  <include file="$(find navstrat_sim)/launch/sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="gui" value="$(arg gui)"/>
  </include>
  <group ns="navigation_strategies">
    <node if="$(arg start_wall_follower)" pkg="navigation_strategies" type="wall_follower" name="wall_follower"
          output="log">
      <param name="wall_follower" value="$(arg wall_follower)"/>
    </node>
    <node if="$(arg start_guidance)" pkg="navigation_strategies" type="radar_guidance" name="radar_guidance"
          output="log"/>
  </group>
</launch>
