<!-- The finger in a scene: floor, lights and named cameras. The finger itself is
     models/index_finger.xml (generated); experiments attach their fixture in code. -->
<mujoco model="index_finger_scene">
  <include file="index_finger.xml"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <quality shadowsize="0"/>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="1 1 1" rgb2="0.85 0.9 0.95" width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.92 0.92 0.92" rgb2="0.85 0.85 0.85" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="20 20"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.1 -0.3 0.4" dir="-0.2 0.6 -0.8" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <geom name="floor" type="plane" size="0.3 0.3 0.01" pos="0 0 -0.12" material="grid" contype="0" conaffinity="0"/>
    <!-- side: looks along +y at the finger's sagittal plane (radial side) -->
    <camera name="side" pos="0.03 -0.26 0.0" xyaxes="1 0 0 0 0 1" fovy="35"/>
    <camera name="oblique" pos="0.20 -0.20 0.12" xyaxes="0.707 0.707 0 -0.3 0.3 0.9" fovy="35"/>
    <camera name="top" pos="0.03 0 0.30" xyaxes="1 0 0 0 1 0" fovy="40"/>
  </worldbody>
</mujoco>
