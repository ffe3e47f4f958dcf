<!--
  cartesian3: a 3-axis Cartesian (gantry) robot, the default plant of tmc_mujoco.

  Kinematic chain: frame (fixed) -> x carriage (slide along world X) -> y carriage (slide along world Y)
  -> z ram + tool (slide along world Z, vertical, under gravity).  The three slide axes are mutually
  perpendicular, so the joint-space mass matrix is exactly diagonal at every configuration and each axis is an
  independent  m_eff*y'' + c*y' = F  (+ m_z*g on z).  See models/README.md for the numbers a, b, u_min, u_max
  that follow from this file.

  Units: SI throughout (m, kg, s, N).  Masses are explicit <inertial> elements (not derived from geom volume
  and density) so that the identified masses are exactly the numbers written here.  The rotational inertias
  (diaginertia) are those of the visible boxes (solid-box formula plus parallel-axis shift); they do not enter
  the dynamics of slide joints but keep the model physically consistent.

  Sources: masses, damping and force limits are design values typical of a small belt/ball-screw gantry
  (carriage masses of a few kg to ~10 kg, continuous drive forces of tens of N, mechanical time constants
  m/c of about 1 s); they are chosen for this project, not taken from a datasheet.
-->
<mujoco model="cartesian3">
  <!-- autolimits: ctrlrange / range imply ctrllimited / limited, so the limits are written once. -->
  <compiler autolimits="true" angle="radian"/>

  <!-- 1 ms RK4: the time-optimal controller is checked against closed-form arcs to ~1e-9, which the explicit
       4th-order integrator reaches at this step for time constants of ~1 s (local error ~ (h/tau)^5). -->
  <!-- noslip: MuJoCo's dry friction (frictionloss) is a soft constraint that creeps at rest without it; with it the
       friction holds exactly and slides by Coulomb's law (tmc_mujoco refuses frictionloss without noslip). -->
  <option timestep="0.001" integrator="RK4" noslip_iterations="20"/>
  <!-- gravity: MuJoCo default 0 0 -9.81 m/s^2, acts along -Z, i.e. only on the z axis. -->

  <default>
    <!-- No contacts anywhere: carriages overlap their rails by design, and contact forces would couple the
         axes and break the decoupled axis model. -->
    <geom type="box" contype="0" conaffinity="0"/>
    <!-- Dry friction of the guides and drives: a few percent of each drive's force (frictionloss per axis below).
         solreffriction 0.002 s, the stiffest time constant MuJoCo allows at this timestep (2 steps): below a
         velocity of ~(F + |force|)/m * timeconst/2 the friction constraint is not saturated and brakes weaker than
         Coulomb's law; the default 0.02 s would make that band ~10x wider and every stop ~2-4 ms slower. -->
    <joint type="slide" limited="true" solreffriction="0.002 1"/>
    <motor gear="1"/>  <!-- gear 1: ctrl is the joint force [N] -->

    <default class="frame">
      <geom rgba="0.35 0.37 0.40 1"/>
    </default>
    <default class="x">
      <!-- damping 20 N*s/m: time constant m_x/c_x = 21.05/20 = 1.05 s.
           armature 0.05 kg: reflected rotor inertia of the x drive (small but nonzero). -->
      <joint axis="1 0 0" range="-0.5 0.5" damping="20" frictionloss="2.0" armature="0.05"/>
      <geom rgba="0.85 0.45 0.15 1"/>
      <!-- +-60 N continuous drive force on the axis that carries all 21 kg. -->
      <motor ctrlrange="-60 60"/>
    </default>
    <default class="y">
      <!-- damping 8 N*s/m: time constant m_y/c_y = 9.03/8 = 1.13 s.  armature 0.03 kg. -->
      <joint axis="0 1 0" range="-0.4 0.4" damping="8" frictionloss="1.2" armature="0.03"/>
      <geom rgba="0.20 0.55 0.85 1"/>
      <!-- +-40 N. -->
      <motor ctrlrange="-40 40"/>
    </default>
    <default class="z">
      <!-- damping 4 N*s/m: time constant m_z/c_z = 3.02/4 = 0.755 s.  armature 0.02 kg. -->
      <joint axis="0 0 1" range="-0.3 0.3" damping="4" frictionloss="1.5" armature="0.02"/>
      <geom rgba="0.25 0.75 0.40 1"/>
      <!-- +-50 N: the hold force is m_z*g = 3.0 kg * 9.81 m/s^2 = 29.43 N (armature carries no weight), leaving
           +20.57 N upward and -79.43 N downward beyond the hold. -->
      <motor ctrlrange="-50 50"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="1.5 -1.5 3" dir="-0.5 0.5 -1" directional="true"/>

    <!-- Fixed frame: base plate, four posts, two rails along X at y = +-0.5 m, rail top at z = 0.92 m. -->
    <body name="frame" childclass="frame">
      <geom name="base" size="0.75 0.65 0.01" pos="0 0 0.01"/>
      <geom name="post_pp" size="0.03 0.03 0.44" pos="0.7 0.5 0.44"/>
      <geom name="post_pn" size="0.03 0.03 0.44" pos="0.7 -0.5 0.44"/>
      <geom name="post_np" size="0.03 0.03 0.44" pos="-0.7 0.5 0.44"/>
      <geom name="post_nn" size="0.03 0.03 0.44" pos="-0.7 -0.5 0.44"/>
      <geom name="rail_p" size="0.75 0.02 0.02" pos="0 0.5 0.9"/>
      <geom name="rail_n" size="0.75 0.02 0.02" pos="0 -0.5 0.9"/>

      <!-- x carriage: bridge beam spanning Y plus two shoes riding the rails.  12 kg = beam 9 kg + 2 x 1.5 kg
           shoes; the COM sits 12.5 mm below the beam axis because of the shoes. -->
      <body name="x_carriage" pos="0 0 1.0" childclass="x">
        <joint name="x"/>
        <inertial pos="0 0 -0.0125" mass="12" diaginertia="1.668325 0.020325 1.6702"/>
        <geom name="x_beam" size="0.05 0.55 0.03"/>
        <geom name="x_shoe_p" size="0.06 0.04 0.03" pos="0 0.5 -0.05"/>
        <geom name="x_shoe_n" size="0.06 0.04 0.03" pos="0 -0.5 -0.05"/>

        <!-- y carriage: a 6 kg plate on the front face of the beam. -->
        <body name="y_carriage" pos="0.08 0 0" childclass="y">
          <joint name="y"/>
          <inertial pos="0 0 0" mass="6" diaginertia="0.0256 0.0146 0.0146"/>
          <geom name="y_plate" size="0.03 0.08 0.08"/>

          <!-- z ram + tool: 3 kg = ram 2.5 kg + tool 0.5 kg. -->
          <body name="z_carriage" pos="0.055 0 0" childclass="z">
            <joint name="z"/>
            <inertial pos="0 0 -0.155" mass="3" diaginertia="0.12108333 0.12108333 0.00111667"/>
            <geom name="z_ram" size="0.025 0.025 0.3" pos="0 0 -0.1"/>
            <geom name="tool" size="0.015 0.015 0.03" pos="0 0 -0.43" rgba="0.9 0.85 0.2 1"/>
            <!-- Tool centre point, 0.46 m below the z carriage frame (0.54 m above the floor at home). -->
            <site name="tool" pos="0 0 -0.46" size="0.01" type="sphere" rgba="1 0.2 0.2 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="x" joint="x" class="x"/>
    <motor name="y" joint="y" class="y"/>
    <motor name="z" joint="z" class="z"/>
  </actuator>

  <keyframe>
    <!-- Workspace centre, at rest.  ctrl 0 (the hold force on z is the controller's job). -->
    <key name="home" qpos="0 0 0" qvel="0 0 0"/>
  </keyframe>
</mujoco>
