<!--
  Cassie biped (Agility Robotics) for the ilc project: our own MJCF, primitive geometry only.
  Masses, inertias, centres of mass, joint axes and ranges, body offsets, gears, torque limits,
  armature, spring stiffness, closed-chain anchors and the standing pose are the figures of
  Agility Robotics' cassie-mujoco-sim model (MIT licence); see assets/README.md.
  Units: metres, kilograms, seconds, radians in the compiled model (angles below in degrees).
-->
<mujoco model="cassie">
  <compiler angle="degree" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0005" solver="Newton" iterations="50" ls_iterations="20" tolerance="1e-8"
          integrator="implicitfast" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="640" offheight="480"/>
    <map znear="0.05"/>
  </visual>

  <default>
    <joint damping="1"/>
    <geom contype="0" conaffinity="0" condim="1" solref="0.005 1" material="body"/>
    <equality solref="0.005 1"/>
    <default class="rod">
      <geom type="capsule" size="0.008" material="rod"/>
    </default>
    <default class="link">
      <geom type="capsule" size="0.025"/>
    </default>
    <!-- Collision geoms touch the floor; the legs also touch each other (left 2/4, right 4/2). -->
    <default class="collision">
      <geom contype="1" material="collision"/>
      <default class="collision-left">
        <geom contype="2" conaffinity="4"/>
      </default>
      <default class="collision-right">
        <geom contype="4" conaffinity="2"/>
      </default>
    </default>
  </default>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" width="128" height="128" rgb1="0.4 0.6 0.8" rgb2="0 0 0"/>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512" rgb1="0.2 0.2 0.2" rgb2="0.3 0.3 0.3"/>
    <material name="floor" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="body" rgba="0.9 0.5 0.1 1"/>
    <material name="rod" rgba="0.6 0.6 0.6 1"/>
    <material name="collision" rgba="0.25 0.25 0.3 1"/>
  </asset>

  <worldbody>
    <geom name="floor" type="plane" size="100 100 0.125" material="floor" condim="3" conaffinity="15"/>
    <light mode="trackcom" pos="0 0 5" dir="0 0 -1"/>
    <light directional="true" pos="0 0 3" dir="0 0 -1" diffuse="0.3 0.3 0.3" specular="0 0 0"/>

    <body name="pelvis" pos="0 0 1.01">
      <camera name="track" pos="0 -3 0.5" xyaxes="1 0 0 0 0.3 1" mode="track"/>
      <inertial pos="0.05066 0.000346 0.02841" mass="10.33" fullinertia="0.085821 0.049222 0.08626 1.276e-05 -0.00016022 -0.000414"/>
      <freejoint name="pelvis"/>
      <geom name="pelvis" type="sphere" size="0.15" pos="0.02 0 0.02" class="collision"/>
      <site name="imu" size="0.01" pos="0.03155 0 -0.07996"/>

      <!-- Left leg -->
      <body name="left-hip-roll" pos="0.021 0.135 0" xyaxes="0 0 -1 0 1 0">
        <inertial pos="-0.01793 0.0001 -0.04428" mass="1.82" fullinertia="0.003431 0.003793 0.002135 -6.65e-07 -0.00084 3.99e-06"/>
        <joint name="left-hip-roll" range="-15 22.5" armature="0.038125"/>
        <geom class="link" fromto="0 0 0 0 0 -0.07"/>
        <body name="left-hip-yaw" pos="0 0 -0.07" xyaxes="0 0 1 0 1 0">
          <inertial pos="0 -1e-05 -0.034277" mass="1.171" fullinertia="0.002443 0.002803 0.000842 -4e-08 2.462e-07 -2.71e-08"/>
          <joint name="left-hip-yaw" range="-22.5 22.5" armature="0.038125"/>
          <geom class="link" fromto="0 0 0 0 0 -0.09"/>
          <body name="left-hip-pitch" pos="0 0 -0.09" xyaxes="0 0 -1 1 0 0">
            <inertial pos="0.05946 5e-05 -0.03581" mass="5.52" fullinertia="0.010898 0.029714 0.030257 -0.0002669 -5.721e-05 9.17e-06"/>
            <joint name="left-hip-pitch" range="-50 80" armature="0.09344"/>
            <geom name="left-thigh" type="capsule" size="0.08" fromto="0 0 -0.04 0.12 0 -0.0355" class="collision"/>
            <body name="left-achilles-rod" pos="0 0 0.045" xyaxes="0.7922 -0.60599 -0.072096 0.60349 0.79547 -0.054922">
              <inertial pos="0.24719 0 0" mass="0.1567" fullinertia="3.754e-06 0.004487 0.004488 -3.74e-08 -1.61e-08 0"/>
              <joint name="left-achilles-rod" type="ball" damping="0.01"/>
              <geom class="rod" fromto="0 0 0 0.5012 0 0"/>
            </body>
            <body name="left-knee" pos="0.12 0 0.0045" xyaxes="0.70711 -0.70711 0 0.70711 0.70711 0">
              <inertial pos="0.023 0.03207 -0.002181" mass="0.7578" fullinertia="0.001376 0.0010335 0.0021637 -0.00039744 -4.085e-05 -5.374e-05"/>
              <joint name="left-knee" ref="-45" range="-164 -37" armature="0.09344"/>
              <geom class="link" fromto="0 0 0 0.06068 0.04741 0"/>
              <body name="left-knee-spring" pos="0.06068 0.08241 0">
                <inertial pos="0.0836 0.0034 0" mass="0.186" fullinertia="5.215e-05 0.00041205 0.0003669 6.87e-06 0 0"/>
                <geom class="rod" fromto="0 0 0 0.16 0.005 0"/>
              </body>
              <body name="left-shin" pos="0.06068 0.04741 0">
                <inertial pos="0.18338 0.001169 0.0002123" mass="0.577" fullinertia="0.00035939 0.014728 0.014707 -0.00020981 2.266e-05 -1.2e-07"/>
                <joint name="left-shin" range="-20 20" stiffness="1500" damping="0.1"/>
                <geom name="left-shin" type="capsule" size="0.04" fromto="0 0 0 0.43476 0.02 0" class="collision-left"/>
                <body name="left-tarsus" pos="0.43476 0.02 0" xyaxes="0.52992 0.84805 0 -0.84805 0.52992 0">
                  <inertial pos="0.11046 -0.03058 -0.00131" mass="0.782" fullinertia="0.00039238 0.013595 0.013674 0.00023651 -4.987e-05 -4.82e-06"/>
                  <joint name="left-tarsus" ref="58" range="50 170" damping="0.1"/>
                  <geom name="left-tarsus" type="capsule" size="0.04" fromto="-0.01269 -0.03059 0.00092 0.408 -0.04 0" class="collision-left"/>
                  <body name="left-heel-spring" pos="-0.01269 -0.03059 0.00092" xyaxes="-0.91211 0.40829 0.036948 -0.40992 -0.90952 -0.068841">
                    <inertial pos="0.081 0.0022 0" mass="0.126" fullinertia="2.959e-05 0.00022231 0.0002007 7.15e-06 -6e-07 1e-07"/>
                    <joint name="left-heel-spring" stiffness="1250" damping="0"/>
                    <geom class="rod" fromto="0 0 0 0.11 0.004 0"/>
                  </body>
                  <body name="left-foot-crank" pos="0.058 -0.034 0.02275">
                    <inertial pos="0.00493 2e-05 -0.00215" mass="0.1261" fullinertia="2.6941e-05 4.9621e-05 6.3362e-05 -2.1e-09 -3.9623e-06 -1.09e-08"/>
                    <joint name="left-foot-crank" range="-140 -30"/>
                    <geom class="rod" fromto="0 0 0 0.055 0 -0.00791"/>
                    <body name="left-plantar-rod" pos="0.055 0 -0.00791">
                      <inertial pos="0.17792 0 0" mass="0.1186" fullinertia="2.779e-06 0.001774 0.001775 -2.34e-08 -8.1e-09 0"/>
                      <joint name="left-plantar-rod" damping="0"/>
                      <geom class="rod" fromto="0 0 0 0.35012 0 0"/>
                    </body>
                  </body>
                  <body name="left-foot" pos="0.408 -0.04 0">
                    <inertial pos="0.00474 0.02748 -0.00014" mass="0.1498" fullinertia="0.00017388 0.00016793 0.00033261 0.00011814 1.36e-06 -4e-07"/>
                    <joint name="left-foot" range="-140 -30" armature="0.01225"/>
                    <geom name="left-foot" type="capsule" size="0.02" fromto="-0.052821 0.092622 0 0.069746 -0.010224 0" class="collision-left" condim="3"/>
                    <site name="left-foot" pos="0.01965 0.05375 0" size="0.005"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- Right leg: the left leg mirrored in the pelvis sagittal plane -->
      <body name="right-hip-roll" pos="0.021 -0.135 0" xyaxes="0 0 -1 0 1 0">
        <inertial pos="-0.01793 0.0001 -0.04428" mass="1.82" fullinertia="0.003431 0.003793 0.002135 6.65e-07 -0.00084 -3.99e-06"/>
        <joint name="right-hip-roll" range="-22.5 15" armature="0.038125"/>
        <geom class="link" fromto="0 0 0 0 0 -0.07"/>
        <body name="right-hip-yaw" pos="0 0 -0.07" xyaxes="0 0 1 0 1 0">
          <inertial pos="0 1e-05 -0.034277" mass="1.171" fullinertia="0.002443 0.002803 0.000842 4e-08 2.462e-07 2.71e-08"/>
          <joint name="right-hip-yaw" range="-22.5 22.5" armature="0.038125"/>
          <geom class="link" fromto="0 0 0 0 0 -0.09"/>
          <body name="right-hip-pitch" pos="0 0 -0.09" xyaxes="0 0 -1 1 0 0">
            <inertial pos="0.05946 5e-05 0.03581" mass="5.52" fullinertia="0.010898 0.029714 0.030257 -0.0002669 5.721e-05 -9.17e-06"/>
            <joint name="right-hip-pitch" range="-50 80" armature="0.09344"/>
            <geom name="right-thigh" type="capsule" size="0.08" fromto="0 0 0.04 0.12 0 0.0355" class="collision"/>
            <body name="right-achilles-rod" pos="0 0 -0.045" xyaxes="0.7922 -0.60599 0.072096 0.60349 0.79547 0.054922">
              <inertial pos="0.24719 0 0" mass="0.1567" fullinertia="3.754e-06 0.004487 0.004488 -3.74e-08 1.61e-08 0"/>
              <joint name="right-achilles-rod" type="ball" damping="0.01"/>
              <geom class="rod" fromto="0 0 0 0.5012 0 0"/>
            </body>
            <body name="right-knee" pos="0.12 0 -0.0045" xyaxes="0.70711 -0.70711 0 0.70711 0.70711 0">
              <inertial pos="0.023 0.03207 0.002181" mass="0.7578" fullinertia="0.001376 0.0010335 0.0021637 -0.00039744 4.085e-05 5.374e-05"/>
              <joint name="right-knee" ref="-45" range="-164 -37" armature="0.09344"/>
              <geom class="link" fromto="0 0 0 0.06068 0.04741 0"/>
              <body name="right-knee-spring" pos="0.06068 0.08241 0">
                <inertial pos="0.0836 0.0034 0" mass="0.186" fullinertia="5.215e-05 0.00041205 0.0003669 6.87e-06 0 0"/>
                <geom class="rod" fromto="0 0 0 0.16 0.005 0"/>
              </body>
              <body name="right-shin" pos="0.06068 0.04741 0">
                <inertial pos="0.18338 0.001169 -0.0002123" mass="0.577" fullinertia="0.00035939 0.014728 0.014707 -0.00020981 -2.266e-05 1.2e-07"/>
                <joint name="right-shin" range="-20 20" stiffness="1500" damping="0.1"/>
                <geom name="right-shin" type="capsule" size="0.04" fromto="0 0 0 0.43476 0.02 0" class="collision-right"/>
                <body name="right-tarsus" pos="0.43476 0.02 0" xyaxes="0.52992 0.84805 0 -0.84805 0.52992 0">
                  <inertial pos="0.11046 -0.03058 0.00131" mass="0.782" fullinertia="0.00039238 0.013595 0.013674 0.00023651 4.987e-05 4.82e-06"/>
                  <joint name="right-tarsus" ref="58" range="50 170" damping="0.1"/>
                  <geom name="right-tarsus" type="capsule" size="0.04" fromto="-0.01269 -0.03059 -0.00092 0.408 -0.04 0" class="collision-right"/>
                  <body name="right-heel-spring" pos="-0.01269 -0.03059 -0.00092" xyaxes="-0.91211 0.40829 -0.036948 -0.40992 -0.90952 0.068841">
                    <inertial pos="0.081 0.0022 0" mass="0.126" fullinertia="2.959e-05 0.00022231 0.0002007 7.15e-06 6e-07 -1e-07"/>
                    <joint name="right-heel-spring" stiffness="1250" damping="0"/>
                    <geom class="rod" fromto="0 0 0 0.11 0.004 0"/>
                  </body>
                  <body name="right-foot-crank" pos="0.058 -0.034 -0.02275">
                    <inertial pos="0.00493 2e-05 0.00215" mass="0.1261" fullinertia="2.6941e-05 4.9621e-05 6.3362e-05 -2.1e-09 3.9623e-06 1.09e-08"/>
                    <joint name="right-foot-crank" range="-140 -30"/>
                    <geom class="rod" fromto="0 0 0 0.055 0 0.00791"/>
                    <body name="right-plantar-rod" pos="0.055 0 0.00791">
                      <inertial pos="0.17792 0 0" mass="0.1186" fullinertia="2.779e-06 0.001774 0.001775 -2.34e-08 8.1e-09 0"/>
                      <joint name="right-plantar-rod" damping="0"/>
                      <geom class="rod" fromto="0 0 0 0.35012 0 0"/>
                    </body>
                  </body>
                  <body name="right-foot" pos="0.408 -0.04 0">
                    <inertial pos="0.00474 0.02748 0.00014" mass="0.1498" fullinertia="0.00017388 0.00016793 0.00033261 0.00011814 -1.36e-06 4e-07"/>
                    <joint name="right-foot" range="-140 -30" armature="0.01225"/>
                    <geom name="right-foot" type="capsule" size="0.02" fromto="-0.052821 0.092622 0 0.069746 -0.010224 0" class="collision-right" condim="3"/>
                    <site name="right-foot" pos="0.01965 0.05375 0" size="0.005"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- The two closed chains of each leg: achilles rod to heel spring, plantar rod to foot. -->
  <equality>
    <connect name="left-achilles-rod" body1="left-achilles-rod" body2="left-heel-spring" anchor="0.5012 0 0"/>
    <connect name="left-plantar-rod" body1="left-plantar-rod" body2="left-foot" anchor="0.35012 0 0"/>
    <connect name="right-achilles-rod" body1="right-achilles-rod" body2="right-heel-spring" anchor="0.5012 0 0"/>
    <connect name="right-plantar-rod" body1="right-plantar-rod" body2="right-foot" anchor="0.35012 0 0"/>
  </equality>

  <!-- Motors at the joint through their gearboxes; ctrl is motor torque (N m), range = motor limit. -->
  <actuator>
    <motor name="left-hip-roll" joint="left-hip-roll" gear="25" ctrlrange="-4.5 4.5"/>
    <motor name="left-hip-yaw" joint="left-hip-yaw" gear="25" ctrlrange="-4.5 4.5"/>
    <motor name="left-hip-pitch" joint="left-hip-pitch" gear="16" ctrlrange="-12.2 12.2"/>
    <motor name="left-knee" joint="left-knee" gear="16" ctrlrange="-12.2 12.2"/>
    <motor name="left-foot" joint="left-foot" gear="50" ctrlrange="-0.9 0.9"/>
    <motor name="right-hip-roll" joint="right-hip-roll" gear="25" ctrlrange="-4.5 4.5"/>
    <motor name="right-hip-yaw" joint="right-hip-yaw" gear="25" ctrlrange="-4.5 4.5"/>
    <motor name="right-hip-pitch" joint="right-hip-pitch" gear="16" ctrlrange="-12.2 12.2"/>
    <motor name="right-knee" joint="right-knee" gear="16" ctrlrange="-12.2 12.2"/>
    <motor name="right-foot" joint="right-foot" gear="50" ctrlrange="-0.9 0.9"/>
  </actuator>

  <!-- Standing pose: pelvis position and quaternion, then per leg hip roll, hip yaw, hip pitch,
       achilles-rod quaternion, knee, shin, tarsus, heel spring, foot crank, plantar rod, foot. -->
  <keyframe>
    <key name="stand" qpos="0 0 1.01 1 0 0 0
      0.0045 0 0.4973 0.9785 -0.0164 0.01787 -0.2049 -1.1997 0 1.4267 0 -1.5244 1.5244 -1.5968
      -0.0045 0 0.4973 0.9786 0.00386 -0.01524 -0.2051 -1.1997 0 1.4267 0 -1.5244 1.5244 -1.5968"/>
  </keyframe>
</mujoco>
