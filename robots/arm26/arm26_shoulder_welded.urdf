<?xml version="1.0"?>
<robot name="arm26">
  <!-- Generated from the OpenSim model 'arm26' (arm26.osim) by `python -m pipeline import-osim`. -->
  <!-- Model credits and licence (attribution required): The OpenSim Development Team (Reinbolt, J; Seth, A; Habib, -->
  <!-- A; Hamner, S) adapted from a model originally created by Kate Holzbaur (11/22/04) License: Creative Commons -->
  <!-- (CCBY 3.0). You are free to distribute, remix, tweak, and build upon this work, even commercially, as long as -->
  <!-- you credit us for the original creation. http://creativecommons.org/licenses/by/3.0/ -->
  <!-- Publications: Holzbaur, K.R.S., Murray, W.M., Delp, S.L. A Model of the Upper Extremity for Simulating -->
  <!-- Musculoskeletal Surgery and Analyzing Neuromuscular Control. Annals of Biomedical Engineering, vol 33, pp -->
  <!-- 829–840, 2005 -->
  <!-- r_shoulder_elev: welded on request; fixed at 0 (its default value) -->
  <!-- bones: 36 meshes on 3 bodies, converted from the model's .vtp files (in Geometry/) into meshes/*.obj, the -->
  <!-- scale factors in the URDF's <mesh scale> -->
  <!-- fixed base (OpenSim ground) -->
  <link name="ground">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
      <mass value="0.0" />
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0" />
    </inertial>
  </link>
  <!-- OpenSim body base -->
  <link name="base">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
      <mass value="0.0" />
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/ground_ribs.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/ground_spine.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/ground_skull.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/ground_jaw.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/ground_r_clavicle.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/ground_r_scapula.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
  </link>
  <!-- OpenSim body r_humerus -->
  <link name="r_humerus">
    <inertial>
      <origin xyz="0.0 -0.180496 0.0" rpy="0 0 0" />
      <mass value="1.864572" />
      <inertia ixx="0.01481" ixy="0.0" ixz="0.0" iyy="0.004551" iyz="0.0" izz="0.013193" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_humerus.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
  </link>
  <!-- OpenSim body r_ulna_radius_hand -->
  <link name="r_ulna_radius_hand">
    <inertial>
      <origin xyz="0.0 -0.181479 0.0" rpy="0 0 0" />
      <mass value="1.534315" />
      <inertia ixx="0.019281" ixy="0.0" ixz="0.0" iyy="0.001571" iyz="0.0" izz="0.020062" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_ulna.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_radius.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_lunate.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_scaphoid.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_pisiform.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_triquetrum.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_capitate.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_trapezium.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_trapezoid.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_hamate.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_1mc.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_2mc.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_3mc.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_4mc.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_5mc.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_thumbprox.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_thumbdist.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_2proxph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_2midph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_2distph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_3proxph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_3midph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_3distph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_4proxph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_4midph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_4distph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_5proxph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_5midph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <mesh filename="meshes/arm_r_5distph.obj" scale="1.0 1.0 1.0" />
      </geometry>
    </visual>
  </link>
  <joint name="offset" type="fixed">
    <parent link="ground" />
    <child link="base" />
    <origin xyz="0.0 0.8 0.0" rpy="0.0 0.0 0.0" />
  </joint>
  <!-- welded at r_shoulder_elev = 0 -->
  <joint name="r_shoulder" type="fixed">
    <parent link="base" />
    <child link="r_humerus" />
    <origin xyz="-0.017545 -0.007 0.17" rpy="0.0 0.0 0.0" />
  </joint>
  <joint name="r_elbow_flex" type="revolute">
    <parent link="r_humerus" />
    <child link="r_ulna_radius_hand" />
    <origin xyz="0.0061 -0.2904 -0.0123" rpy="0.0 0.0 0.0" />
    <axis xyz="0.04940000998917986 0.036600009991983457 0.9981082497813831" />
    <limit lower="0.0" upper="2.26892803" effort="0" velocity="0" />
  </joint>
</robot>
