<mujoco model="quadtrack scene">
  <!-- The world: z up, SI units. The physics timestep is set from the scenario's physics rate at load time
       (sim/world.py); the value here is the default 500 Hz. -->
  <!-- elliptic friction cones with impratio 10: stiff friction, so a quad standing on the moving car does not
       creep under its jolts (MuJoCo's own advice against slip); they matter only in contact -->
  <option timestep="0.002" integrator="implicitfast" gravity="0 0 -9.81" density="0" viscosity="0" cone="elliptic" impratio="10"/>

  <include file="quadrotor.xml"/>
  <include file="car.xml"/>

  <statistic center="0 0 0.8" extent="4"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="-130" elevation="-25" offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="64" height="384"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
      markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 10" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane"/>
  </worldbody>
</mujoco>
