<!--
  paper_axis: one slide axis reproducing the example of the paper (Section IV) exactly:
      x1' = x2,  x2' = a*x2 + b*u,  a = 1 [1/s],  b = 2 [(m/s^2)/N],  |u| <= 3 [N].

  With m*x'' + c*x' = gear*ctrl:  a = -c/m,  b = gear/m.
      m = 0.5 kg, armature 0   ->  m_eff = 0.5 kg  (exact in binary floating point)
      c = -0.5 N*s/m           ->  a = -(-0.5)/0.5 = +1   (negative damping: the paper's unstable drift;
                                                          the MuJoCo compiler accepts it)
      gear = 1, ctrl in [-3, 3] ->  b = 1/0.5 = 2,  u_max = 3,  u_min = -3
  The joint is horizontal (world X) and gravity (default, along -Z) is perpendicular to it, so the gravity
  load on the axis is exactly 0 and u = ctrl.  Unlimited: the paper's trajectories leave +-3 m.
  Units: SI (m, kg, s, N).  Source: the paper's example parameters a = 1, b = 2, u_max = 3.
-->
<mujoco model="paper_axis">
  <compiler autolimits="true" angle="radian"/>
  <!-- 1 ms RK4, the same integrator settings as the gantry. -->
  <option timestep="0.001" integrator="RK4"/>

  <default>
    <geom type="box" contype="0" conaffinity="0"/>
  </default>

  <worldbody>
    <light name="key" pos="0 -2 3" dir="0 0.5 -1" directional="true"/>
    <!-- A long visual rail along X; the paper's motions span several metres. -->
    <geom name="rail" size="6 0.02 0.02" pos="0 0 -0.07" rgba="0.35 0.37 0.40 1"/>
    <body name="cart" pos="0 0 0">
      <!-- limited="false": explicit, so autolimits cannot turn a range on by accident. -->
      <joint name="x" type="slide" axis="1 0 0" limited="false" damping="-0.5" armature="0"/>
      <!-- 0.5 kg; diaginertia of a 0.1 m solid cube (irrelevant for a slide joint). -->
      <inertial pos="0 0 0" mass="0.5" diaginertia="0.00083333 0.00083333 0.00083333"/>
      <geom name="cart" size="0.05 0.05 0.05" rgba="0.85 0.45 0.15 1"/>
    </body>
  </worldbody>

  <actuator>
    <!-- gear 1: ctrl = u = force [N]. -->
    <motor name="x" joint="x" gear="1" ctrlrange="-3 3"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0" qvel="0"/>
  </keyframe>
</mujoco>
