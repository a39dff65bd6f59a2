<?xml version="1.0"?>
<!--
  Runner: the 22 kg trotting quadruped of Luo et al., "CPG-Based Control Scheme
  for Quadruped Robot to Withstand the Lateral Impact".

  This file is the single home of the robot's geometry and mass. The controller
  reads every derived quantity (hip offsets, thigh and shank lengths l_h, l_k,
  neutral angles theta and gamma, hip-to-foot distance d, standing height, LM
  joint range) from the MultibodyPlant built from this file
  (runner_drake/systems/model.py, RunnerGeometry); nothing here is retyped in Python.

  Frames: x forward, y left, z up (Drake convention). The paper's lateral axis
  (positive to the robot's right) is -y; runner_drake/frames.py holds that map.

  Dimensions (the paper gives 22 kg and no dimensions; these are chosen so that
  the bare trot withstands what the paper's Runner withstands, 160 N for 0.2 s at
  t = 2.5 s, and falls at 220 N: docs/PAPER.md, "The calibrated Runner"):
    torso box            0.56 x 0.42 x 0.12 m, 14.0 kg
    hips                 x = +-0.24 m, y = +-0.22 m from the torso centre
    thigh l_h, shank l_k 0.21 m, 0.21 m
    neutral angles       theta = gamma = 30 deg from vertical (joint zero = standing posture:
                         the foot is directly below the hip, d = 2 * 0.21 * cos 30 deg = 0.364 m)
    foot                 sphere, radius 0.02 m (compliant hydroelastic); no friction
                         here: the scenario's ground.friction is the foot-ground
                         coefficient (runner_drake/systems/model.py set_robot_friction)
    per leg              LM housing 0.6 kg, thigh 0.9 kg, shank 0.4 kg, foot 0.1 kg
    total                22.0 kg
    LM joint PD          2000 N/m, 100 N s/m (in-plant): compliant enough for a smooth
                         trot; the paper strategy's lead screw stiffens it (reflex.paper)

  Legs 1 LF, 2 RF, 3 RH, 4 LH (paper numbering). Each leg has
    <leg>_lm_joint    laterally movable (LM) joint. The paper's linkage (a lead screw
                      drives a slide x_L; a five-bar linkage moves the foot by
                      foot = 5.5 x_L fore, 6.08 x_L hind, Eq. 1) cannot be written in
                      URDF; it is modelled as a prismatic joint at the hip whose
                      coordinate is the foot's lateral displacement itself (the
                      linear relation of Eq. 1 is kept in the controller). Positive =
                      the leg moves to the robot's left (+y). Travel +-0.19 m covers the
                      slide travel 0.03 m of the config (0.165 m fore, 0.182 m hind).
    <leg>_hip_joint   hip pitch. Axis -y: positive = foot swings forward.
    <leg>_knee_joint  knee. Axis +y: positive = foot moves backward. Fore legs bend as
                      elbows (knee behind the hip-foot line, so flexion moves the foot
                      forward and up: negative), hind legs as knees (knee ahead of it,
                      flexion is positive): with y < 0 in swing this is the paper's
                      sign +1 (elbow) / -1 (knee) of Eq. 14.
  Actuators: SimpleTransmission with effort limits and in-plant PD gains
  (drake:controller_gains), reflected rotor inertia (drake:rotor_inertia x gear_ratio^2).
-->
<robot name="runner" xmlns:drake="http://drake.mit.edu">
  <link name="torso">
    <inertial>
      <origin xyz="0.000000 0.000000 0.000000" rpy="0 0 0"/>
      <mass value="14.0"/>
      <inertia ixx="0.222600" ixy="0" ixz="0" iyy="0.382667" iyz="0" izz="0.571667"/>
    </inertial>
    <visual>
      <geometry><box size="0.56 0.42 0.12"/></geometry>
      <material name="runner_body"><color rgba="0.85 0.45 0.1 1"/></material>
    </visual>
    <collision name="torso_collision">
      <geometry><box size="0.56 0.42 0.12"/></geometry>
    </collision>
  </link>

  <!-- leg LF (elbow) -->
  <link name="lf_lm_link">
    <inertial>
      <origin xyz="0.000000 0.000000 0.000000" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00036" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <geometry><box size="0.08 0.06 0.06"/></geometry>
      <material name="runner_joint"><color rgba="0.2 0.2 0.2 1"/></material>
    </visual>
  </link>
  <joint name="lf_lm_joint" type="prismatic">
    <parent link="torso"/>
    <child link="lf_lm_link"/>
    <origin xyz="0.24 0.22 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.19" upper="0.19" effort="600" velocity="3"/>
    <dynamics damping="1.0"/>
  </joint>
  <link name="lf_thigh">
    <inertial>
      <origin xyz="-0.052500 0.000000 -0.090933" rpy="0 -2.617994 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0034174" ixy="0" ixz="0" iyy="0.0034174" iyz="0" izz="0.00018"/>
    </inertial>
    <visual>
      <origin xyz="-0.052500 0 -0.090933" rpy="0 -2.617994 0"/>
      <geometry><cylinder radius="0.022" length="0.21"/></geometry>
      <material name="runner_leg"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision name="lf_thigh_collision">
      <origin xyz="-0.052500 0 -0.090933" rpy="0 -2.617994 0"/>
      <geometry><cylinder radius="0.022" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="lf_hip_joint" type="revolute">
    <parent link="lf_lm_link"/>
    <child link="lf_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="1.0" effort="40" velocity="15"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="lf_shank">
    <inertial>
      <origin xyz="0.052500 0.000000 -0.090933" rpy="0 2.617994 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00149748" ixy="0" ixz="0" iyy="0.00149748" iyz="0" izz="4.5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.052500 0 -0.090933" rpy="0 2.617994 0"/>
      <geometry><cylinder radius="0.015" length="0.21"/></geometry>
      <material name="runner_leg"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision name="lf_shank_collision">
      <origin xyz="0.052500 0 -0.090933" rpy="0 2.617994 0"/>
      <geometry><cylinder radius="0.015" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="lf_knee_joint" type="revolute">
    <parent link="lf_thigh"/>
    <child link="lf_shank"/>
    <origin xyz="-0.105000 0 -0.181865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="40" velocity="15"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="lf_foot">
    <inertial>
      <origin xyz="0.000000 0.000000 0.000000" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="runner_foot"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision name="lf_foot_collision">
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus value="5.0e6"/>
        <drake:mesh_resolution_hint value="0.04"/>
        <drake:hunt_crossley_dissipation value="5.0"/>
        <drake:relaxation_time value="0.01"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="lf_foot_joint" type="fixed">
    <parent link="lf_shank"/>
    <child link="lf_foot"/>
    <origin xyz="0.105000 0 -0.181865" rpy="0 0 0"/>
  </joint>

  <!-- leg RF (elbow) -->
  <link name="rf_lm_link">
    <inertial>
      <origin xyz="0.000000 0.000000 0.000000" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00036" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <geometry><box size="0.08 0.06 0.06"/></geometry>
      <material name="runner_joint"><color rgba="0.2 0.2 0.2 1"/></material>
    </visual>
  </link>
  <joint name="rf_lm_joint" type="prismatic">
    <parent link="torso"/>
    <child link="rf_lm_link"/>
    <origin xyz="0.24 -0.22 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.19" upper="0.19" effort="600" velocity="3"/>
    <dynamics damping="1.0"/>
  </joint>
  <link name="rf_thigh">
    <inertial>
      <origin xyz="-0.052500 0.000000 -0.090933" rpy="0 -2.617994 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0034174" ixy="0" ixz="0" iyy="0.0034174" iyz="0" izz="0.00018"/>
    </inertial>
    <visual>
      <origin xyz="-0.052500 0 -0.090933" rpy="0 -2.617994 0"/>
      <geometry><cylinder radius="0.022" length="0.21"/></geometry>
      <material name="runner_leg"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision name="rf_thigh_collision">
      <origin xyz="-0.052500 0 -0.090933" rpy="0 -2.617994 0"/>
      <geometry><cylinder radius="0.022" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="rf_hip_joint" type="revolute">
    <parent link="rf_lm_link"/>
    <child link="rf_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="1.0" effort="40" velocity="15"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="rf_shank">
    <inertial>
      <origin xyz="0.052500 0.000000 -0.090933" rpy="0 2.617994 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00149748" ixy="0" ixz="0" iyy="0.00149748" iyz="0" izz="4.5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.052500 0 -0.090933" rpy="0 2.617994 0"/>
      <geometry><cylinder radius="0.015" length="0.21"/></geometry>
      <material name="runner_leg"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision name="rf_shank_collision">
      <origin xyz="0.052500 0 -0.090933" rpy="0 2.617994 0"/>
      <geometry><cylinder radius="0.015" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="rf_knee_joint" type="revolute">
    <parent link="rf_thigh"/>
    <child link="rf_shank"/>
    <origin xyz="-0.105000 0 -0.181865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="40" velocity="15"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="rf_foot">
    <inertial>
      <origin xyz="0.000000 0.000000 0.000000" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="runner_foot"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision name="rf_foot_collision">
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus value="5.0e6"/>
        <drake:mesh_resolution_hint value="0.04"/>
        <drake:hunt_crossley_dissipation value="5.0"/>
        <drake:relaxation_time value="0.01"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="rf_foot_joint" type="fixed">
    <parent link="rf_shank"/>
    <child link="rf_foot"/>
    <origin xyz="0.105000 0 -0.181865" rpy="0 0 0"/>
  </joint>

  <!-- leg RH (knee) -->
  <link name="rh_lm_link">
    <inertial>
      <origin xyz="0.000000 0.000000 0.000000" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00036" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <geometry><box size="0.08 0.06 0.06"/></geometry>
      <material name="runner_joint"><color rgba="0.2 0.2 0.2 1"/></material>
    </visual>
  </link>
  <joint name="rh_lm_joint" type="prismatic">
    <parent link="torso"/>
    <child link="rh_lm_link"/>
    <origin xyz="-0.24 -0.22 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.19" upper="0.19" effort="600" velocity="3"/>
    <dynamics damping="1.0"/>
  </joint>
  <link name="rh_thigh">
    <inertial>
      <origin xyz="0.052500 0.000000 -0.090933" rpy="0 2.617994 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0034174" ixy="0" ixz="0" iyy="0.0034174" iyz="0" izz="0.00018"/>
    </inertial>
    <visual>
      <origin xyz="0.052500 0 -0.090933" rpy="0 2.617994 0"/>
      <geometry><cylinder radius="0.022" length="0.21"/></geometry>
      <material name="runner_leg"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision name="rh_thigh_collision">
      <origin xyz="0.052500 0 -0.090933" rpy="0 2.617994 0"/>
      <geometry><cylinder radius="0.022" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="rh_hip_joint" type="revolute">
    <parent link="rh_lm_link"/>
    <child link="rh_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="1.0" effort="40" velocity="15"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="rh_shank">
    <inertial>
      <origin xyz="-0.052500 0.000000 -0.090933" rpy="0 -2.617994 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00149748" ixy="0" ixz="0" iyy="0.00149748" iyz="0" izz="4.5e-05"/>
    </inertial>
    <visual>
      <origin xyz="-0.052500 0 -0.090933" rpy="0 -2.617994 0"/>
      <geometry><cylinder radius="0.015" length="0.21"/></geometry>
      <material name="runner_leg"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision name="rh_shank_collision">
      <origin xyz="-0.052500 0 -0.090933" rpy="0 -2.617994 0"/>
      <geometry><cylinder radius="0.015" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="rh_knee_joint" type="revolute">
    <parent link="rh_thigh"/>
    <child link="rh_shank"/>
    <origin xyz="0.105000 0 -0.181865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="40" velocity="15"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="rh_foot">
    <inertial>
      <origin xyz="0.000000 0.000000 0.000000" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="runner_foot"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision name="rh_foot_collision">
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus value="5.0e6"/>
        <drake:mesh_resolution_hint value="0.04"/>
        <drake:hunt_crossley_dissipation value="5.0"/>
        <drake:relaxation_time value="0.01"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="rh_foot_joint" type="fixed">
    <parent link="rh_shank"/>
    <child link="rh_foot"/>
    <origin xyz="-0.105000 0 -0.181865" rpy="0 0 0"/>
  </joint>

  <!-- leg LH (knee) -->
  <link name="lh_lm_link">
    <inertial>
      <origin xyz="0.000000 0.000000 0.000000" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00036" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <geometry><box size="0.08 0.06 0.06"/></geometry>
      <material name="runner_joint"><color rgba="0.2 0.2 0.2 1"/></material>
    </visual>
  </link>
  <joint name="lh_lm_joint" type="prismatic">
    <parent link="torso"/>
    <child link="lh_lm_link"/>
    <origin xyz="-0.24 0.22 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.19" upper="0.19" effort="600" velocity="3"/>
    <dynamics damping="1.0"/>
  </joint>
  <link name="lh_thigh">
    <inertial>
      <origin xyz="0.052500 0.000000 -0.090933" rpy="0 2.617994 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0034174" ixy="0" ixz="0" iyy="0.0034174" iyz="0" izz="0.00018"/>
    </inertial>
    <visual>
      <origin xyz="0.052500 0 -0.090933" rpy="0 2.617994 0"/>
      <geometry><cylinder radius="0.022" length="0.21"/></geometry>
      <material name="runner_leg"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision name="lh_thigh_collision">
      <origin xyz="0.052500 0 -0.090933" rpy="0 2.617994 0"/>
      <geometry><cylinder radius="0.022" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="lh_hip_joint" type="revolute">
    <parent link="lh_lm_link"/>
    <child link="lh_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="1.0" effort="40" velocity="15"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="lh_shank">
    <inertial>
      <origin xyz="-0.052500 0.000000 -0.090933" rpy="0 -2.617994 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00149748" ixy="0" ixz="0" iyy="0.00149748" iyz="0" izz="4.5e-05"/>
    </inertial>
    <visual>
      <origin xyz="-0.052500 0 -0.090933" rpy="0 -2.617994 0"/>
      <geometry><cylinder radius="0.015" length="0.21"/></geometry>
      <material name="runner_leg"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision name="lh_shank_collision">
      <origin xyz="-0.052500 0 -0.090933" rpy="0 -2.617994 0"/>
      <geometry><cylinder radius="0.015" length="0.21"/></geometry>
    </collision>
  </link>
  <joint name="lh_knee_joint" type="revolute">
    <parent link="lh_thigh"/>
    <child link="lh_shank"/>
    <origin xyz="0.105000 0 -0.181865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="40" velocity="15"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="lh_foot">
    <inertial>
      <origin xyz="0.000000 0.000000 0.000000" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="1.6e-05"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="runner_foot"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision name="lh_foot_collision">
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus value="5.0e6"/>
        <drake:mesh_resolution_hint value="0.04"/>
        <drake:hunt_crossley_dissipation value="5.0"/>
        <drake:relaxation_time value="0.01"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="lh_foot_joint" type="fixed">
    <parent link="lh_shank"/>
    <child link="lh_foot"/>
    <origin xyz="-0.105000 0 -0.181865" rpy="0 0 0"/>
  </joint>

  <transmission name="lf_lm_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lf_lm_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="lf_lm_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="300"/>
      <drake:controller_gains p="2000.0" d="100.0"/>
    </actuator>
  </transmission>

  <transmission name="lf_hip_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lf_hip_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="lf_hip_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="30"/>
      <drake:controller_gains p="200.0" d="5.0"/>
    </actuator>
  </transmission>

  <transmission name="lf_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lf_knee_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="lf_knee_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="30"/>
      <drake:controller_gains p="200.0" d="5.0"/>
    </actuator>
  </transmission>

  <transmission name="rf_lm_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="rf_lm_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="rf_lm_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="300"/>
      <drake:controller_gains p="2000.0" d="100.0"/>
    </actuator>
  </transmission>

  <transmission name="rf_hip_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="rf_hip_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="rf_hip_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="30"/>
      <drake:controller_gains p="200.0" d="5.0"/>
    </actuator>
  </transmission>

  <transmission name="rf_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="rf_knee_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="rf_knee_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="30"/>
      <drake:controller_gains p="200.0" d="5.0"/>
    </actuator>
  </transmission>

  <transmission name="rh_lm_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="rh_lm_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="rh_lm_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="300"/>
      <drake:controller_gains p="2000.0" d="100.0"/>
    </actuator>
  </transmission>

  <transmission name="rh_hip_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="rh_hip_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="rh_hip_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="30"/>
      <drake:controller_gains p="200.0" d="5.0"/>
    </actuator>
  </transmission>

  <transmission name="rh_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="rh_knee_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="rh_knee_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="30"/>
      <drake:controller_gains p="200.0" d="5.0"/>
    </actuator>
  </transmission>

  <transmission name="lh_lm_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lh_lm_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="lh_lm_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="300"/>
      <drake:controller_gains p="2000.0" d="100.0"/>
    </actuator>
  </transmission>

  <transmission name="lh_hip_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lh_hip_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="lh_hip_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="30"/>
      <drake:controller_gains p="200.0" d="5.0"/>
    </actuator>
  </transmission>

  <transmission name="lh_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lh_knee_joint">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="lh_knee_actuator">
      <drake:rotor_inertia value="1.0e-5"/>
      <drake:gear_ratio value="30"/>
      <drake:controller_gains p="200.0" d="5.0"/>
    </actuator>
  </transmission>

  <!-- Self-collision: a leg's links, and the torso, never collide with each other;
       two different legs do (the paper's condition iii, "No interference occurs
       between any two legs", is then something a run can violate: a crossing
       step is a contact between two legs). robot.leg_collisions: false filters
       leg-leg pairs out. -->
  <drake:collision_filter_group name="lf_leg">
    <drake:member link="torso"/>
    <drake:member link="lf_lm_link"/>
    <drake:member link="lf_thigh"/>
    <drake:member link="lf_shank"/>
    <drake:member link="lf_foot"/>
    <drake:ignored_collision_filter_group name="lf_leg"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="rf_leg">
    <drake:member link="torso"/>
    <drake:member link="rf_lm_link"/>
    <drake:member link="rf_thigh"/>
    <drake:member link="rf_shank"/>
    <drake:member link="rf_foot"/>
    <drake:ignored_collision_filter_group name="rf_leg"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="rh_leg">
    <drake:member link="torso"/>
    <drake:member link="rh_lm_link"/>
    <drake:member link="rh_thigh"/>
    <drake:member link="rh_shank"/>
    <drake:member link="rh_foot"/>
    <drake:ignored_collision_filter_group name="rh_leg"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="lh_leg">
    <drake:member link="torso"/>
    <drake:member link="lh_lm_link"/>
    <drake:member link="lh_thigh"/>
    <drake:member link="lh_shank"/>
    <drake:member link="lh_foot"/>
    <drake:ignored_collision_filter_group name="lh_leg"/>
  </drake:collision_filter_group>
</robot>
