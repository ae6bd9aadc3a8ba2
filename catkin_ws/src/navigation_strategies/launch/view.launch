<launch>
  <!-- RViz on a run: roslaunch navigation_strategies view.launch [bag:=FILE rate:=R]
       Without bag: the view of the graph running on this ROS master (start it with rviz:=false).
       With bag: replays it (rosbag play, publishing the clock, at rate R) into the same view; the run's world is read from
       its run_info. -->
  <arg name="bag" default=""/>                <!-- a recorded bag to replay (empty: the running graph) -->
  <arg name="rate" default="1"/>              <!-- replay speed factor, e.g. 20 for long runs -->
  <arg name="world" default="$(find navstrat_sim)/worlds/entonnoir.yaml"/> <!-- drawn until a run_info names one -->
  <param if="$(eval bag != '')" name="/use_sim_time" value="true"/>
  <node if="$(eval bag != '')" pkg="navigation_strategies" type="play_bag" name="play_bag" output="screen"
        required="true" args="&quot;$(arg bag)&quot; $(arg rate)"/>
  <include file="$(find navigation_strategies)/launch/rviz.launch.xml">
    <arg name="world" value="$(arg world)"/>
  </include>
</launch>
