<launch>
  <!-- The live view: the viz node (field, robot, trail, status markers; the laser's static tf) and, with
       rviz:=true, RViz on config/navstrat.rviz (without a display: one line, and the run goes on headless).
       Included by the gating launch files, navstrat_sim's sim.launch (rviz:=true) and view.launch. -->
  <arg name="rviz" default="true"/>
  <arg name="world" default="$(find navstrat_sim)/worlds/entonnoir.yaml"/>
  <group ns="navigation_strategies">
    <node pkg="navigation_strategies" type="viz" name="viz" output="screen">
      <param name="world" value="$(arg world)"/>
    </node>
  </group>
  <node if="$(arg rviz)" pkg="navigation_strategies" type="open_rviz" name="rviz" output="screen"
        args="_config:=$(find navigation_strategies)/config/navstrat.rviz"/>
</launch>
