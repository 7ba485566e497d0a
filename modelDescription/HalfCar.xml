<?xml version="1.0" encoding="UTF-8"?>
<!--
  The single source of truth for the HalfCar FMU's interface.
  build.rs reads this file and generates from it both the FMI 2.0 modelDescription.xml that goes
  into fmu/HalfCar.fmu and the Rust table of variables the runtime dispatches on. Value references
  are the 0-based position of a <variable> in this file; the GUID is a hash of the interface.
  Units are SI. Signs: positions up positive, pitch phi positive nose down (front attachment point
  at x_b - b1 phi, rear at x_b + b2 phi), u1/u2 push the body up and the wheel down.
-->
<fmu modelIdentifier="HalfCar"
     description="Linear active half-car suspension (front/rear wheel, body heave and pitch) over a cosine road bump, from 'Design and Comparative Analysis of Multiple MIMO Controllers for a Half-Car Suspension System', eq. (1)-(4)"
     stopTime="10" stepSize="0.001">
  <logCategory name="logStatusError" description="Calls refused with fmi2Error: wrong state, bad arguments, bad values"/>
  <logCategory name="logStatusWarning" description="Calls that succeed with fmi2Warning"/>
  <logCategory name="logEvents" description="Lifecycle: instantiate, initialization, reset, terminate"/>
  <logCategory name="logAll" description="Every call"/>

  <!-- Physical parameters (plant.md): they reproduce the paper's printed A (eq. 4), B*, B-bar (eq. 13). -->
  <variable name="m_b" causality="parameter" variability="fixed" type="Real" start="1794.01" unit="kg" min="0" positive="true" description="Body (sprung) mass"/>
  <variable name="I_pitch" causality="parameter" variability="fixed" type="Real" start="3443.06" unit="kg.m2" min="0" positive="true" description="Body pitch moment of inertia about the centre of mass"/>
  <variable name="b1" causality="parameter" variability="fixed" type="Real" start="1.271" unit="m" min="0" positive="true" description="Distance from the centre of mass to the front axle"/>
  <variable name="b2" causality="parameter" variability="fixed" type="Real" start="1.71299" unit="m" min="0" positive="true" description="Distance from the centre of mass to the rear axle"/>
  <variable name="k_sf" causality="parameter" variability="fixed" type="Real" start="28949.6" unit="N/m" min="0" description="Front suspension stiffness"/>
  <variable name="c_sf" causality="parameter" variability="fixed" type="Real" start="2497.98" unit="N.s/m" min="0" description="Front suspension damping"/>
  <variable name="k_sr" causality="parameter" variability="fixed" type="Real" start="11115.7" unit="N/m" min="0" description="Rear suspension stiffness"/>
  <variable name="c_sr" causality="parameter" variability="fixed" type="Real" start="2494.57" unit="N.s/m" min="0" description="Rear suspension damping"/>
  <variable name="m_wf" causality="parameter" variability="fixed" type="Real" start="87.145" unit="kg" min="0" positive="true" description="Front unsprung (wheel) mass"/>
  <variable name="m_wr" causality="parameter" variability="fixed" type="Real" start="139.996" unit="kg" min="0" positive="true" description="Rear unsprung (wheel) mass"/>
  <variable name="k_tf" causality="parameter" variability="fixed" type="Real" start="199989" unit="N/m" min="0" description="Front tyre stiffness"/>
  <variable name="k_tr" causality="parameter" variability="fixed" type="Real" start="199929" unit="N/m" min="0" description="Rear tyre stiffness"/>
  <variable name="c_tr" causality="parameter" variability="fixed" type="Real" start="1509.3" unit="N.s/m" min="0" description="Rear wheel damping to ground, on the absolute wheel velocity (needed by the printed A(4,4) = -28.6)"/>

  <!-- Road bump, eq. (1): y(t) = H/2 (1 - cos(2 pi v t / L)) for 0 <= t <= L/v. -->
  <variable name="bump_height" causality="parameter" variability="fixed" type="Real" start="0.1" unit="m" min="-1" max="1" description="Bump height H (negative: a pothole)"/>
  <variable name="bump_length" causality="parameter" variability="fixed" type="Real" start="0.5" unit="m" min="0" positive="true" description="Bump length L along the road"/>
  <variable name="speed" causality="parameter" variability="fixed" type="Real" start="16.666666666666668" unit="m/s" min="0" positive="true" description="Vehicle speed v (60 km/h)"/>
  <variable name="bump_time" causality="parameter" variability="fixed" type="Real" start="3" unit="s" min="0" description="Time at which the front wheel meets the bump"/>
  <variable name="rear_delay_enabled" causality="parameter" variability="fixed" type="Boolean" start="true" description="true: the rear wheel meets the bump (b1+b2)/speed after the front; false: at the same time"/>

  <!-- Inputs -->
  <variable name="u1" causality="input" variability="continuous" type="Real" start="0" unit="N" description="Front actuator force, pushing the body up and the front wheel down"/>
  <variable name="u2" causality="input" variability="continuous" type="Real" start="0" unit="N" description="Rear actuator force, pushing the body up and the rear wheel down"/>
  <variable name="road_front" causality="input" variability="continuous" type="Real" start="0" unit="m" description="Extra road height under the front tyre, added to the built-in bump"/>
  <variable name="road_rear" causality="input" variability="continuous" type="Real" start="0" unit="m" description="Extra road height under the rear tyre, added to the built-in bump"/>

  <!-- Outputs: the eight states (eq. 3 order), then derived quantities. -->
  <variable name="x_f" causality="output" variability="continuous" type="Real" state="true" unit="m" description="Front wheel vertical displacement (state 1)"/>
  <variable name="v_f" causality="output" variability="continuous" type="Real" state="true" unit="m/s" description="Front wheel vertical velocity (state 2)"/>
  <variable name="x_r" causality="output" variability="continuous" type="Real" state="true" unit="m" description="Rear wheel vertical displacement (state 3)"/>
  <variable name="v_r" causality="output" variability="continuous" type="Real" state="true" unit="m/s" description="Rear wheel vertical velocity (state 4)"/>
  <variable name="phi" causality="output" variability="continuous" type="Real" state="true" unit="rad" description="Body pitch angle (state 5, output 2)"/>
  <variable name="phi_dot" causality="output" variability="continuous" type="Real" state="true" unit="rad/s" description="Body pitch rate (state 6)"/>
  <variable name="x_b" causality="output" variability="continuous" type="Real" state="true" unit="m" description="Body heave displacement at the centre of mass (state 7, output 1)"/>
  <variable name="v_b" causality="output" variability="continuous" type="Real" state="true" unit="m/s" description="Body heave velocity (state 8)"/>
  <variable name="suspension_deflection_front" causality="output" variability="continuous" type="Real" unit="m" description="Front suspension extension x_b - b1 phi - x_f"/>
  <variable name="suspension_deflection_rear" causality="output" variability="continuous" type="Real" unit="m" description="Rear suspension extension x_b + b2 phi - x_r"/>
  <variable name="tyre_deflection_front" causality="output" variability="continuous" type="Real" unit="m" dependsOn="road_front" description="Front tyre extension x_f - road height; the tyre lifts off when it exceeds the static compression"/>
  <variable name="tyre_deflection_rear" causality="output" variability="continuous" type="Real" unit="m" dependsOn="road_rear" description="Rear tyre extension x_r - road height"/>
  <variable name="a_b" causality="output" variability="continuous" type="Real" unit="m/s2" dependsOn="u1 u2" description="Body heave acceleration dv_b/dt"/>
  <variable name="road_height_front" causality="output" variability="continuous" type="Real" unit="m" dependsOn="road_front" description="Road height under the front tyre: bump plus road_front"/>
  <variable name="road_height_rear" causality="output" variability="continuous" type="Real" unit="m" dependsOn="road_rear" description="Road height under the rear tyre: delayed bump plus road_rear"/>
</fmu>
