<launch>
  <!-- The simulator alone. Speeds in: /simu_fastsim/speed_left, speed_right.
       rviz:=true also opens the RViz view of the field, the robot and its laser (package navigation_strategies). -->
  <arg name="world" default="$(find navstrat_sim)/worlds/entonnoir.yaml"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="gui" default="false"/>
  <arg name="rviz" default="false"/>
  <arg name="use_sim_time" default="true"/>
  <arg name="timing" default="ros"/>  <!-- ros | lockstep (3 steps per tick, each waiting for the gating's answer) -->
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <node pkg="navstrat_sim" type="simu_fastsim" name="simu_fastsim" output="screen" required="true">
    <param name="world" value="$(arg world)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="gui" value="$(arg gui)"/>
    <param name="timing" value="$(arg timing)"/>
  </node>
  <include if="$(arg rviz)" file="$(find navigation_strategies)/launch/rviz.launch.xml">
    <arg name="world" value="$(arg world)"/>
  </include>
</launch>
