<?xml version="1.0"?>
<!--
  F450-class quadcopter for the harness (written for this project).

  1.5 kg, 450 mm motor-to-motor diagonal (motors at +-0.1591 m along body x and y),
  10-inch propellers (rotor radius 0.127 m), thrust-to-weight 2.0 (7.36 N per motor).
  Inertia from a lumped-mass estimate: four 60 g motors at 0.225 m, 120 g of arms,
  a 0.9 kg centre body (battery, electronics) of 0.15 x 0.15 x 0.10 m.

  Rotor thrust, yaw torque and drag enter as external_reactions driven by the
  FCS (Systems/f450_autopilot.xml): it is simpler to control exactly than a
  JSBSim engine + propeller and costs the same per step.

  Structural frame: x aft, y right, z up, origin at the centre of gravity.
  Contacts: units 0-3 are the skid feet (BOGEY), units 4-8 crash points
  (STRUCTURE: four motor pods and the top of the body).
-->
<fdm_config name="f450" version="2.0" release="BETA">
  <fileheader>
    <author>harness</author>
    <description>F450-class quadcopter, external-reaction rotors, PX4-like autopilot in the FCS</description>
  </fileheader>

  <metrics>
    <wingarea unit="M2">0.05</wingarea>
    <wingspan unit="M">0.45</wingspan>
    <chord unit="M">0.11</chord>
    <location name="AERORP" unit="M"><x>0</x><y>0</y><z>0</z></location>
    <location name="EYEPOINT" unit="M"><x>0</x><y>0</y><z>0</z></location>
    <location name="VRP" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2">0.0095</ixx>
    <iyy unit="KG*M2">0.0095</iyy>
    <izz unit="KG*M2">0.0175</izz>
    <ixy unit="KG*M2">0</ixy>
    <ixz unit="KG*M2">0</ixz>
    <iyz unit="KG*M2">0</iyz>
    <emptywt unit="KG">1.5</emptywt>
    <location name="CG" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </mass_balance>

  <ground_reactions>
    <!-- skid feet: 1000 N/m and 30 N s/m each (clean at 240 Hz, about 3.7 mm static sag) -->
    <contact type="BOGEY" name="skid_front_left">
      <location unit="M"><x>-0.10</x><y>-0.11</y><z>-0.17</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction><rolling_friction>0.5</rolling_friction>
      <spring_coeff unit="N/M">1000</spring_coeff><damping_coeff unit="N/M/SEC">30</damping_coeff>
      <max_steer unit="DEG">0</max_steer><brake_group>NONE</brake_group><retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="skid_front_right">
      <location unit="M"><x>-0.10</x><y>0.11</y><z>-0.17</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction><rolling_friction>0.5</rolling_friction>
      <spring_coeff unit="N/M">1000</spring_coeff><damping_coeff unit="N/M/SEC">30</damping_coeff>
      <max_steer unit="DEG">0</max_steer><brake_group>NONE</brake_group><retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="skid_rear_left">
      <location unit="M"><x>0.10</x><y>-0.11</y><z>-0.17</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction><rolling_friction>0.5</rolling_friction>
      <spring_coeff unit="N/M">1000</spring_coeff><damping_coeff unit="N/M/SEC">30</damping_coeff>
      <max_steer unit="DEG">0</max_steer><brake_group>NONE</brake_group><retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="skid_rear_right">
      <location unit="M"><x>0.10</x><y>0.11</y><z>-0.17</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction><rolling_friction>0.5</rolling_friction>
      <spring_coeff unit="N/M">1000</spring_coeff><damping_coeff unit="N/M/SEC">30</damping_coeff>
      <max_steer unit="DEG">0</max_steer><brake_group>NONE</brake_group><retractable>0</retractable>
    </contact>
    <!-- crash points: they touch only when the vehicle is on its side or upside down -->
    <contact type="STRUCTURE" name="pod_front_right">
      <location unit="M"><x>-0.1591</x><y>0.1591</y><z>0.03</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">3000</spring_coeff><damping_coeff unit="N/M/SEC">80</damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="pod_rear_left">
      <location unit="M"><x>0.1591</x><y>-0.1591</y><z>0.03</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">3000</spring_coeff><damping_coeff unit="N/M/SEC">80</damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="pod_front_left">
      <location unit="M"><x>-0.1591</x><y>-0.1591</y><z>0.03</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">3000</spring_coeff><damping_coeff unit="N/M/SEC">80</damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="pod_rear_right">
      <location unit="M"><x>0.1591</x><y>0.1591</y><z>0.03</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">3000</spring_coeff><damping_coeff unit="N/M/SEC">80</damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="top">
      <location unit="M"><x>0</x><y>0</y><z>0.08</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">3000</spring_coeff><damping_coeff unit="N/M/SEC">80</damping_coeff>
    </contact>
  </ground_reactions>

  <system file="f450_autopilot"/>

  <external_reactions>
    <!-- rotor thrust along body -z; PX4 quad-X numbering: 1 front-right, 2 rear-left, 3 front-left, 4 rear-right -->
    <force name="rotor1" frame="BODY" unit="LBS">
      <location unit="M"><x>-0.1591</x><y>0.1591</y><z>0.03</z></location>
      <direction><x>0</x><y>0</y><z>-1</z></direction>
    </force>
    <force name="rotor2" frame="BODY" unit="LBS">
      <location unit="M"><x>0.1591</x><y>-0.1591</y><z>0.03</z></location>
      <direction><x>0</x><y>0</y><z>-1</z></direction>
    </force>
    <force name="rotor3" frame="BODY" unit="LBS">
      <location unit="M"><x>-0.1591</x><y>-0.1591</y><z>0.03</z></location>
      <direction><x>0</x><y>0</y><z>-1</z></direction>
    </force>
    <force name="rotor4" frame="BODY" unit="LBS">
      <location unit="M"><x>0.1591</x><y>0.1591</y><z>0.03</z></location>
      <direction><x>0</x><y>0</y><z>-1</z></direction>
    </force>
    <!-- rotor + body drag from the air-relative velocity, applied at the CG, body axes -->
    <force name="drag_x" frame="BODY" unit="LBS">
      <location unit="M"><x>0</x><y>0</y><z>0</z></location>
      <direction><x>1</x><y>0</y><z>0</z></direction>
    </force>
    <force name="drag_y" frame="BODY" unit="LBS">
      <location unit="M"><x>0</x><y>0</y><z>0</z></location>
      <direction><x>0</x><y>1</y><z>0</z></direction>
    </force>
    <force name="drag_z" frame="BODY" unit="LBS">
      <location unit="M"><x>0</x><y>0</y><z>0</z></location>
      <direction><x>0</x><y>0</y><z>1</z></direction>
    </force>
    <!-- the inertial force of a moving carrier's frame (harness/dynamics/carrier.py): JSBSim then flies
         in a frame that translates with the pad, whose acceleration a gives every mass the force -m a;
         its direction and magnitude are set by the harness, zero (no force) otherwise -->
    <force name="carrier_frame" frame="LOCAL" unit="LBS">
      <location unit="M"><x>0</x><y>0</y><z>0</z></location>
      <direction><x>0</x><y>0</y><z>1</z></direction>
    </force>
    <!-- net rotor reaction torque about body z (down) -->
    <moment name="yaw_torque" frame="BODY" unit="LBSFT">
      <direction><x>0</x><y>0</y><z>1</z></direction>
    </moment>
  </external_reactions>

  <!-- all aerodynamic forces are the drag external_reactions above -->
  <aerodynamics>
    <axis name="X"/>
    <axis name="Y"/>
    <axis name="Z"/>
    <axis name="ROLL"/>
    <axis name="PITCH"/>
    <axis name="YAW"/>
  </aerodynamics>
</fdm_config>
