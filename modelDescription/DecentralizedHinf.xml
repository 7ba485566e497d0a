<?xml version="1.0" encoding="UTF-8"?>
<!--
  The single source of truth for the DecentralizedHinf FMU's interface (see HalfCar.xml for the format).
  Controller: K(s) = Dec(s) diag(k(s), k(s)): the inverse decoupler of PI method 1,
  Dec = G^-1 p^2/(s + p)^2 (so that G Dec = diag(g), g = p^2/(s + p)^2), and the central H-infinity
  controller k of the SISO S/KS problem on g with Skogestad's weight
  w = ((s/M^(1/n) + omega_B)/(s + omega_B A^(1/n)))^n (the weight of eq. 15 is unreadable) and Wu = wu,
  its modes faster than reduction_cutoff residualized. Order 8 + 2 x (2 + n - 2) = 10 by default.
  Direct feedthrough (the decoupler and the residualized modes). docs/DESIGNS.md section 7.
  Controller states (Model Exchange): the residualized SISO controller of loop 1 and of loop 2 (1 state each by
  default), then the decoupler's 8 (2 x 2 filter states, the 4 zero dynamics of the plant). Model Exchange
  declares 10 (ws_order = 1, two modes residualized per loop): with another order an ME instance refuses
  fmi2ExitInitializationMode (the runtime checks the count).
-->
<fmu modelIdentifier="DecentralizedHinf"
     description="Decentralized H-infinity (section 3.2.4, eq. 15-17): inverse decoupler with fast poles p, one SISO S/KS design per loop (Skogestad weight M = 2, A = 1e-4, omega_B = 100 rad/s, Wu = 1e-11), roll-off poles near 4e8 rad/s residualized; cancels the plant's undamped zero at 47.9 rad/s (the front wheel keeps oscillating)"
     stopTime="10" stepSize="1e-5">
  <logCategory name="logStatusError" description="Calls refused with fmi2Error: wrong state, bad arguments, bad values"/>
  <logCategory name="logStatusWarning" description="Calls that succeed with fmi2Warning"/>
  <logCategory name="logEvents" description="Lifecycle: instantiate, initialization, reset, terminate"/>
  <logCategory name="logAll" description="Every call"/>

  <!-- Design parameters -->
  <variable name="p" causality="parameter" variability="fixed" type="Real" start="1000" unit="rad/s" min="0" positive="true" description="Fast filter pole of the decoupler: Dec = G^-1 p^2/(s + p)^2 per channel"/>
  <variable name="ws_M" causality="parameter" variability="fixed" type="Real" start="2" unit="1" min="0" positive="true" description="Skogestad weight: high-frequency bound, |S| &lt;= gamma M there"/>
  <variable name="ws_A" causality="parameter" variability="fixed" type="Real" start="1e-4" unit="1" min="0" positive="true" description="Skogestad weight: low-frequency bound, |S(0)| &lt;= gamma A"/>
  <variable name="ws_omega_B" causality="parameter" variability="fixed" type="Real" start="100" unit="rad/s" min="0" positive="true" description="Skogestad weight: bandwidth omega_B (|w| crosses 1 near it)"/>
  <variable name="ws_order" causality="parameter" variability="fixed" type="Integer" start="1" min="1" max="8" description="Skogestad weight: order n"/>
  <variable name="wu" causality="parameter" variability="fixed" type="Real" start="1e-11" unit="1" min="0" positive="true" description="Control weight Wu = wu I of eq. (11), (16)"/>
  <variable name="gamma_tolerance" causality="parameter" variability="fixed" type="Real" start="1e-6" unit="1" min="1e-12" max="0.1" description="Relative tolerance of the gamma bisection: gamma_opt is achievable, gamma_opt (1 - gamma_tolerance) is not"/>
  <variable name="gamma_factor" causality="parameter" variability="fixed" type="Real" start="1.01" unit="1" min="1" max="100" description="The SISO controller is the central one at gamma = gamma_factor x gamma_opt (gamma_opt is the weight's bound 1/M here, where the formulas break down)"/>
  <variable name="reduction_cutoff" causality="parameter" variability="fixed" type="Real" start="1e6" unit="rad/s" min="0" positive="true" description="SISO controller modes faster than this (|pole|) are residualized (replaced by their static gain); with wu = 1e-11 they are a roll-off pair near 4e8 rad/s"/>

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
  <variable name="u1" causality="output" variability="continuous" type="Real" unit="N" dependsOn="x_b phi x_b_ref phi_ref" description="Front actuator force, connect to the HalfCar input u1"/>
  <variable name="u2" causality="output" variability="continuous" type="Real" unit="N" dependsOn="x_b phi x_b_ref phi_ref" description="Rear actuator force, connect to the HalfCar input u2"/>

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
  <variable name="siso_order_full" causality="calculatedParameter" variability="fixed" type="Integer" description="Order of each SISO H-infinity controller as synthesized (before the residualization)"/>
  <variable name="fastest_discarded_pole" causality="calculatedParameter" variability="fixed" type="Real" unit="rad/s" description="Largest |pole| of the residualized SISO controller modes (0 if none)"/>
  <variable name="crossover" causality="calculatedParameter" variability="fixed" type="Real" unit="rad/s" description="Gain crossover of each decoupled loop g k (the MIMO loop broken at either channel is exactly this loop)"/>
  <variable name="phase_margin" causality="calculatedParameter" variability="fixed" type="Real" description="Phase margin of each decoupled loop at its crossover, degrees"/>
  <variable name="loop_change_at_crossover" causality="calculatedParameter" variability="fixed" type="Real" unit="1" description="|L_reduced / L_full - 1| of the decoupled loop at the crossover: the change the residualization causes"/>
  <!-- Controller states (Model Exchange): x_c of the design, in its order. -->
  <variable name="xc_1" causality="local" variability="continuous" type="Real" state="true" description="Controller state 1 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_2" causality="local" variability="continuous" type="Real" state="true" description="Controller state 2 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_3" causality="local" variability="continuous" type="Real" state="true" description="Controller state 3 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_4" causality="local" variability="continuous" type="Real" state="true" description="Controller state 4 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_5" causality="local" variability="continuous" type="Real" state="true" description="Controller state 5 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_6" causality="local" variability="continuous" type="Real" state="true" description="Controller state 6 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_7" causality="local" variability="continuous" type="Real" state="true" description="Controller state 7 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_8" causality="local" variability="continuous" type="Real" state="true" description="Controller state 8 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_9" causality="local" variability="continuous" type="Real" state="true" description="Controller state 9 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_10" causality="local" variability="continuous" type="Real" state="true" description="Controller state 10 of 10 (mixed units: see the design in docs/DESIGNS.md)"/>
</fmu>
