<?xml version="1.0" encoding="UTF-8"?>
<!--
  The single source of truth for the CentralizedHinf FMU's interface (see HalfCar.xml for the format).
  Controller: the Glover-Doyle central H-infinity controller of the S/KS mixed-sensitivity problem
  (Ws = diag(w, w), w = ws_gain ((s + ws_zero)/(s + ws_pole))^ws_order, Wu = wu I) at
  gamma = gamma_factor x gamma_opt, order 8 + 2 ws_order (14 by default). Strictly proper: no direct
  feedthrough. The synthesis runs when the FMU leaves initialization, for the plant parameters below;
  docs/DESIGNS.md section 6 defines it exactly.
  Controller states (Model Exchange): the 14 of the central controller, one per state of the generalized plant
  [x_Ws (2 ws_order); x_G (8)] in the synthesis' coordinates. Model Exchange declares 14 (ws_order = 3): with
  another ws_order an ME instance refuses fmi2ExitInitializationMode (the runtime checks the count).
-->
<fmu modelIdentifier="CentralizedHinf"
     description="Centralized H-infinity (section 3.1.2, eq. 10-12): S/KS mixed sensitivity with Ws = diag(w, w), w = 0.066667 (s+11.45)^3/(s+0.2154)^3, Wu = 1e-11 I, central controller at 1.0094 gamma_opt, which reproduces eq. (12)"
     stopTime="10" stepSize="1e-4">
  <logCategory name="logStatusError" description="Calls refused with fmi2Error: wrong state, bad arguments, bad values"/>
  <logCategory name="logStatusWarning" description="Calls that succeed with fmi2Warning"/>
  <logCategory name="logEvents" description="Lifecycle: instantiate, initialization, reset, terminate"/>
  <logCategory name="logAll" description="Every call"/>

  <!-- Design parameters -->
  <variable name="ws_gain" causality="parameter" variability="fixed" type="Real" start="0.066667" unit="1" min="0" positive="true" description="Gain of the performance weight w(s) = ws_gain ((s + ws_zero)/(s + ws_pole))^ws_order (eq. 10: 0.066667 = 1/M, M = 15)"/>
  <variable name="ws_zero" causality="parameter" variability="fixed" type="Real" start="11.45" unit="rad/s" min="0" positive="true" description="Zero of the performance weight (eq. 10: 11.45 = omega_B M^(1/3), omega_B = 4.643 rad/s)"/>
  <variable name="ws_pole" causality="parameter" variability="fixed" type="Real" start="0.2154" unit="rad/s" min="0" positive="true" description="Pole of the performance weight (eq. 10: 0.2154 = omega_B A^(1/3), A = 1e-4)"/>
  <variable name="ws_order" causality="parameter" variability="fixed" type="Integer" start="3" min="1" max="8" description="Order n of the performance weight (number of repeated zero/pole pairs)"/>
  <variable name="wu" causality="parameter" variability="fixed" type="Real" start="1e-11" unit="1" min="0" positive="true" description="Control weight Wu = wu I of eq. (11), (16)"/>
  <variable name="gamma_tolerance" causality="parameter" variability="fixed" type="Real" start="1e-6" unit="1" min="1e-12" max="0.1" description="Relative tolerance of the gamma bisection: gamma_opt is achievable, gamma_opt (1 - gamma_tolerance) is not"/>
  <variable name="gamma_factor" causality="parameter" variability="fixed" type="Real" start="1.0094" unit="1" min="1" max="100" description="The controller is the central one at gamma = gamma_factor x gamma_opt; 1.0094 reproduces the printed controller of eq. (12)"/>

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
  <variable name="x_b" causality="input" variability="continuous" type="Real" start="0" unit="m" description="Body heave x_b, connect to the HalfCar output x_b (plant output 1)"/>
  <variable name="phi" causality="input" variability="continuous" type="Real" start="0" unit="rad" description="Body pitch phi, connect to the HalfCar output phi (plant output 2)"/>
  <variable name="x_b_ref" causality="input" variability="continuous" type="Real" start="0" unit="m" description="Reference of the body heave x_b"/>
  <variable name="phi_ref" causality="input" variability="continuous" type="Real" start="0" unit="rad" description="Reference of the body pitch phi"/>

  <!-- Outputs -->
  <variable name="u1" causality="output" variability="continuous" type="Real" unit="N" description="Front actuator force, connect to the HalfCar input u1"/>
  <variable name="u2" causality="output" variability="continuous" type="Real" unit="N" description="Rear actuator force, connect to the HalfCar input u2"/>

  <!-- Results of the design -->
  <variable name="controller_order" causality="calculatedParameter" variability="fixed" type="Integer" description="Number of states of the controller as realized in this FMU"/>
  <variable name="gamma_opt" causality="calculatedParameter" variability="fixed" type="Real" unit="1" description="Smallest achievable gamma found by the bisection (to gamma_tolerance, relative)"/>
  <variable name="gamma" causality="calculatedParameter" variability="fixed" type="Real" unit="1" description="The gamma of the central controller in this FMU: gamma_factor x gamma_opt"/>
  <variable name="closed_loop_norm" causality="calculatedParameter" variability="fixed" type="Real" unit="1" description="H-infinity norm of the weighted closed loop [Ws S; Wu K S] of the synthesized controller (at most gamma)"/>
  <variable name="riccati_residual" causality="calculatedParameter" variability="fixed" type="Real" unit="1" description="Largest relative residual of the X and Y Riccati equations of the synthesis (refused above 1e-9)"/>
  <variable name="closed_loop_slowest_pole" causality="calculatedParameter" variability="fixed" type="Real" unit="1/s" description="Real part of the slowest pole (largest real part) of the continuous-time closed loop of this controller and the linear plant with the parameters above; negative: stable"/>
  <variable name="wheel_hop_pole_real" causality="calculatedParameter" variability="fixed" type="Real" unit="1/s" description="Real part of the closed-loop pole nearest +47.9j (the front wheel on its tyre, the plant's transmission zero sqrt(k_tf/m_wf))"/>
  <variable name="wheel_hop_pole_imag" causality="calculatedParameter" variability="fixed" type="Real" unit="rad/s" description="Imaginary part of the closed-loop pole nearest +47.9j"/>
  <variable name="wheel_hop_damping" causality="calculatedParameter" variability="fixed" type="Real" unit="1" description="Damping ratio -Re/|p| of the closed-loop pole nearest +47.9j"/>
  <!-- Controller states (Model Exchange): x_c of the design, in its order. -->
  <variable name="xc_1" causality="local" variability="continuous" type="Real" state="true" description="Controller state 1 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_2" causality="local" variability="continuous" type="Real" state="true" description="Controller state 2 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_3" causality="local" variability="continuous" type="Real" state="true" description="Controller state 3 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_4" causality="local" variability="continuous" type="Real" state="true" description="Controller state 4 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_5" causality="local" variability="continuous" type="Real" state="true" description="Controller state 5 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_6" causality="local" variability="continuous" type="Real" state="true" description="Controller state 6 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_7" causality="local" variability="continuous" type="Real" state="true" description="Controller state 7 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_8" causality="local" variability="continuous" type="Real" state="true" description="Controller state 8 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_9" causality="local" variability="continuous" type="Real" state="true" description="Controller state 9 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_10" causality="local" variability="continuous" type="Real" state="true" description="Controller state 10 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_11" causality="local" variability="continuous" type="Real" state="true" description="Controller state 11 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_12" causality="local" variability="continuous" type="Real" state="true" description="Controller state 12 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_13" causality="local" variability="continuous" type="Real" state="true" description="Controller state 13 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_14" causality="local" variability="continuous" type="Real" state="true" description="Controller state 14 of 14 (mixed units: see the design in docs/DESIGNS.md)"/>
</fmu>
