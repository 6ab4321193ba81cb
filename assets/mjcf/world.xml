<!-- The smass-mj world template: options, visual settings, assets, water, lights, the
     top-down camera. smass_mj/world.py adds the ships (ship.xml), obstacles, arena walls
     and target markers for each scenario. Geom groups: 0 obstacles (collide, seen by the
     rangefinder), 2 visual only (water, markers, hull meshes, wall boxes), 3 hull
     collision capsules and wall planes (collide, seen by the rangefinder, hidden in
     renders). -->
<mujoco model="smass-world">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.1" integrator="implicitfast" gravity="0 0 -9.81">
    <flag energy="disable"/>
  </option>
  <size memory="2M"/>
  <visual>
    <global offwidth="1280" offheight="960" fovy="45"/>
    <quality shadowsize="1024" offsamples="0"/>
    <headlight ambient="0.35 0.35 0.38" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <map znear="0.01" zfar="200"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.15 0.25 0.45"
             width="256" height="256"/>
    <texture name="water" type="2d" builtin="checker" rgb1="0.10 0.30 0.50" rgb2="0.12 0.34 0.55"
             width="256" height="256" mark="none"/>
    <material name="water" texture="water" texrepeat="30 30" reflectance="0" specular="0.3"/>
    <material name="obstacle" rgba="0.55 0.45 0.35 1" specular="0.1"/>
    <material name="box" rgba="0.50 0.50 0.52 1" specular="0.1"/>
    <material name="wall" rgba="0.85 0.75 0.30 1"/>
    <material name="target" rgba="0.65 0.20 0.85 0.75"/>
    <material name="hull" rgba="0.92 0.92 0.95 1" specular="0.4"/>
    <material name="target_ship" rgba="0.85 0.30 0.20 1" specular="0.4"/>
    <material name="collision" rgba="0.2 0.9 0.2 0.4"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 20" dir="-0.3 -0.4 -1" diffuse="0.6 0.6 0.55"
           castshadow="false"/>
    <geom name="water" type="plane" size="0 0 0.1" material="water" group="2" contype="0"
          conaffinity="0"/>
    <camera name="top" pos="0 0 20" xyaxes="1 0 0 0 1 0" fovy="45"/>
  </worldbody>
</mujoco>
