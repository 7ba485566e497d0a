<?xml version="1.0" encoding="UTF-8"?>
<!--
  The single source of truth for the DecentralizedPIStateFeedback FMU's interface (see HalfCar.xml for the format).
  Controller states: the integrals of e_x_b and e_phi (order 2). Inputs: all eight plant states.
  The design runs when the FMU leaves initialization, for the plant parameters below (same names,
  defaults and units as the HalfCar FMU). Error e = r - y; docs/DESIGNS.md defines the design exactly.
-->
<fmu modelIdentifier="DecentralizedPIStateFeedback"
     description="Decentralized PI, method 2 (section 3.2.2, eq. 13): state-feedback decoupling u = (B*)^-1 (-B-bar x + v), y'' = v, and per channel v = kp e + ki integral(e) - kd y' with all three poles at -w_c; the road does not reach x_b, phi in continuous time (C A E = 0)"
     stopTime="10" stepSize="0.001">
  <logCategory name="logStatusError" description="Calls refused with fmi2Error: wrong state, bad arguments, bad values"/>
  <logCategory name="logStatusWarning" description="Calls that succeed with fmi2Warning"/>
  <logCategory name="logEvents" description="Lifecycle: instantiate, initialization, reset, terminate"/>
  <logCategory name="logAll" description="Every call"/>

  <!-- Design parameters -->
  <variable name="w_c" causality="parameter" variability="fixed" type="Real" start="10" unit="rad/s" min="0" positive="true" description="Outer loops: s^3 + kd s^2 + kp s + ki = (s + w_c)^3 on each channel"/>

  <!-- Plant parameters the design uses: copied from HalfCar.xml -->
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

  <!-- Inputs -->
  <variable name="x_f" causality="input" variability="continuous" type="Real" start="0" unit="m" description="Front wheel displacement, connect to HalfCar x_f"/>
  <variable name="v_f" causality="input" variability="continuous" type="Real" start="0" unit="m/s" description="Front wheel velocity, connect to HalfCar v_f"/>
  <variable name="x_r" causality="input" variability="continuous" type="Real" start="0" unit="m" description="Rear wheel displacement, connect to HalfCar x_r"/>
  <variable name="v_r" causality="input" variability="continuous" type="Real" start="0" unit="m/s" description="Rear wheel velocity, connect to HalfCar v_r"/>
  <variable name="phi" causality="input" variability="continuous" type="Real" start="0" unit="rad" description="Body pitch, connect to HalfCar phi"/>
  <variable name="phi_dot" causality="input" variability="continuous" type="Real" start="0" unit="rad/s" description="Body pitch rate, connect to HalfCar phi_dot"/>
  <variable name="x_b" causality="input" variability="continuous" type="Real" start="0" unit="m" description="Body heave, connect to HalfCar x_b"/>
  <variable name="v_b" causality="input" variability="continuous" type="Real" start="0" unit="m/s" description="Body heave velocity, connect to HalfCar v_b"/>
  <variable name="x_b_ref" causality="input" variability="continuous" type="Real" start="0" unit="m" description="Reference of the body heave x_b"/>
  <variable name="phi_ref" causality="input" variability="continuous" type="Real" start="0" unit="rad" description="Reference of the body pitch phi"/>

  <!-- Outputs -->
  <variable name="u1" causality="output" variability="continuous" type="Real" unit="N" dependsOn="x_f v_f x_r v_r phi phi_dot x_b v_b x_b_ref phi_ref" description="Front actuator force, connect to the HalfCar input u1"/>
  <variable name="u2" causality="output" variability="continuous" type="Real" unit="N" dependsOn="x_f v_f x_r v_r phi phi_dot x_b v_b x_b_ref phi_ref" description="Rear actuator force, connect to the HalfCar input u2"/>

  <!-- Results of the design -->
  <variable name="kp" causality="calculatedParameter" variability="fixed" type="Real" description="Outer-loop proportional gain 3 w_c^2 (1/s2), both channels"/>
  <variable name="ki" causality="calculatedParameter" variability="fixed" type="Real" description="Outer-loop integral gain w_c^3 (1/s3), both channels"/>
  <variable name="kd" causality="calculatedParameter" variability="fixed" type="Real" unit="1/s" description="Outer-loop rate gain 3 w_c, both channels"/>
  <variable name="controller_order" causality="calculatedParameter" variability="fixed" type="Integer" description="Number of states of the controller as realized in this FMU"/>
  <variable name="closed_loop_slowest_pole" causality="calculatedParameter" variability="fixed" type="Real" unit="1/s" description="Real part of the slowest pole (largest real part) of the continuous-time closed loop of this controller and the linear plant with the parameters above; negative: stable"/>
  <variable name="wheel_hop_pole_real" causality="calculatedParameter" variability="fixed" type="Real" unit="1/s" description="Real part of the closed-loop pole nearest +47.9j (the front wheel on its tyre, the plant's transmission zero sqrt(k_tf/m_wf))"/>
  <variable name="wheel_hop_pole_imag" causality="calculatedParameter" variability="fixed" type="Real" unit="rad/s" description="Imaginary part of the closed-loop pole nearest +47.9j"/>
  <variable name="wheel_hop_damping" causality="calculatedParameter" variability="fixed" type="Real" unit="1" description="Damping ratio -Re/|p| of the closed-loop pole nearest +47.9j"/>

  <!-- Controller states (Model Exchange): x_c of the design, in its order. -->
  <variable name="xc_1" causality="local" variability="continuous" type="Real" state="true" description="Controller state 1 of 2 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_2" causality="local" variability="continuous" type="Real" state="true" description="Controller state 2 of 2 (mixed units: see the design in docs/DESIGNS.md)"/>
</fmu>
