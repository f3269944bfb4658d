<?xml version='1.0' encoding='UTF-8'?>
<!-- PlotJuggler layout for the crane_absorber node's topics (root namespace).
     Open a bag's .mcap file (File > Load data), or stream with "ROS2 Topic Subscriber",
     then load this layout (File > Load layout). JointState series are keyed by joint name:
     /joint_states/<payload_swing|absorber_swing|hoist>/<position|velocity>. -->
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab containers="1" tab_name="swing">
   <Container>
    <DockSplitter orientation="-" count="3" sizes="0.35;0.35;0.3">
     <DockArea name="swing angle (rad)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="30.000000" top="0.100000" bottom="-0.100000"/>
       <limitY/>
       <curve name="/joint_states/payload_swing/position" color="#1f77b4"/>
       <curve name="/joint_states/absorber_swing/position" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="swing amplitude (rad)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="30.000000" top="0.100000" bottom="0.000000"/>
       <limitY/>
       <curve name="/payload/swing_amplitude/data" color="#1f77b4"/>
       <curve name="/absorber/swing_amplitude/data" color="#ff7f0e"/>
       <curve name="/baseline/swing_amplitude/data" color="#7f7f7f"/>
      </plot>
     </DockArea>
     <DockArea name="cable length (m), hoist speed (m/s)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="30.000000" top="20.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/joint_states/hoist/position" color="#9467bd"/>
       <curve name="/joint_states/hoist/velocity" color="#8c564b"/>
       <curve name="/hoist_length/data" color="#e377c2"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab containers="1" tab_name="payload">
   <Container>
    <DockSplitter orientation="|" count="2" sizes="0.5;0.5">
     <DockArea name="payload path z over x (m)">
      <plot style="Lines" mode="XYPlot" flip_x="false" flip_y="false">
       <range left="-2.000000" right="2.000000" top="0.000000" bottom="-25.000000"/>
       <limitY/>
       <curve name="/payload/position/point/[x;z]" curve_x="/payload/position/point/x" curve_y="/payload/position/point/z" color="#1f77b4"/>
      </plot>
     </DockArea>
     <DockArea name="payload amplitude (rad) over cable length (m)">
      <plot style="Dots" mode="XYPlot" flip_x="false" flip_y="false">
       <range left="5.000000" right="40.000000" top="0.100000" bottom="0.000000"/>
       <limitY/>
       <curve name="amplitude_vs_cable_length" curve_x="/joint_states/hoist/position" curve_y="/payload/swing_amplitude/data" color="#d62728"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab containers="1" tab_name="rates">
   <Container>
    <DockSplitter orientation="-" count="2" sizes="0.5;0.5">
     <DockArea name="swing rate (rad/s)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="30.000000" top="0.100000" bottom="-0.100000"/>
       <limitY/>
       <curve name="/joint_states/payload_swing/velocity" color="#1f77b4"/>
       <curve name="/joint_states/absorber_swing/velocity" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="inputs: external force (N), suspension acceleration (m/s^2)">
      <plot style="Steps" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="30.000000" top="1.000000" bottom="-1.000000"/>
       <limitY/>
       <curve name="/external_force/vector/x" color="#2ca02c"/>
       <curve name="/suspension/acceleration/vector/x" color="#17becf"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <customMathEquations/>
 <snippets/>
</root>
