<?xml version='1.0' encoding='UTF-8'?>
<!-- PlotJuggler layout for slip_monitor_node's outputs over time (doc/visualisation.md):
     the friction use Q_i per contact (1 = slip), the slip flags, the grasp margin Q [N] and the grip
     advice (gap [m] and grip force [N], one panel each). The per-sample numbers come from ~/state, a JointState whose
     joint names are the fields, so the time axis is the sample's header stamp (use_header_stamp).
       ros2 run plotjuggler plotjuggler -l $(ros2 pkg prefix slip_monitor)/share/slip_monitor/layouts/slip_monitor.plotjuggler.xml -->
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab tab_name="slip_monitor" containers="1">
   <Container>
    <DockSplitter orientation="-" sizes="0.2;0.2;0.2;0.2;0.2" count="5">
     <DockArea name="friction use Q_i (1 = slip)">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="15" bottom="0" top="1.5"/>
       <limitY min="0"/>
       <curve name="/slip_monitor/state/friction_use_1/position" color="#1f77b4"/>
       <curve name="/slip_monitor/state/friction_use_2/position" color="#d62728"/>
      </plot>
     </DockArea>
     <DockArea name="slip flags (1 = slipping)">
      <plot mode="TimeSeries" style="Steps" flip_x="false" flip_y="false">
       <range left="0" right="15" bottom="-0.1" top="1.1"/>
       <limitY/>
       <curve name="/slip_monitor/state/slip_1/position" color="#1f77b4"/>
       <curve name="/slip_monitor/state/slip_2/position" color="#d62728"/>
       <curve name="/slip_monitor/state/grasp_lost/position" color="#7f7f7f"/>
      </plot>
     </DockArea>
     <DockArea name="grasp margin Q [N] (higher is better)">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="15" bottom="0" top="3"/>
       <limitY min="0"/>
       <curve name="/slip_monitor/state/grasp_margin/position" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="grip advice: the widest gap that holds [m]">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="15" bottom="0.03" top="0.055"/>
       <limitY/>
       <curve name="/slip_monitor/grip_advice/gripper_finger_gap/position" color="#9467bd"/>
      </plot>
     </DockArea>
     <DockArea name="grip advice: its grip force F_ob [N]">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="15" bottom="0" top="5"/>
       <limitY min="0"/>
       <curve name="/slip_monitor/grip_advice/gripper_finger_gap/effort" color="#ff7f0e"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <Plugins>
  <plugin ID="DataLoad ROS2 bags">
   <use_header_stamp value="true"/>
   <discard_large_arrays value="true"/>
   <max_array_size value="100"/>
   <boolean_strings_to_number value="true"/>
   <remove_suffix_from_strings value="true"/>
  </plugin>
  <plugin ID="ROS2 Topic Subscriber">
   <use_header_stamp value="true"/>
   <discard_large_arrays value="true"/>
   <max_array_size value="100"/>
   <boolean_strings_to_number value="true"/>
   <remove_suffix_from_strings value="true"/>
   <selected_topics value="/slip_monitor/state;/slip_monitor/grip_advice"/>
  </plugin>
 </Plugins>
 <previouslyLoaded_Datafiles/>
 <previouslyLoaded_Streamer name="ROS2 Topic Subscriber"/>
</root>
