<?xml version="1.0" encoding="UTF-8"?>
<!--
  The single source of truth for the DecentralizedPID FMU's interface (see HalfCar.xml for the format).
  Controller states: integral and derivative filter of each PID (order 4).
  The design runs when the FMU leaves initialization, for the plant parameters below (same names,
  defaults and units as the HalfCar FMU). Error e = r - y; docs/DESIGNS.md defines the design exactly.
-->
<fmu modelIdentifier="DecentralizedPID"
     description="Decentralized PID (section 3.2.3): u1 from e_x_b on G11 and u2 from e_phi on G22, each P + I/s + D N s/(s+N) with zeros at z1, z2, filter pole N and crossover w_c (the paper's gains, eq. 14, are not printed)"
     stopTime="10" stepSize="0.001">
  <logCategory name="logStatusError" description="Calls refused with fmi2Error: wrong state, bad arguments, bad values"/>
  <logCategory name="logStatusWarning" description="Calls that succeed with fmi2Warning"/>
  <logCategory name="logEvents" description="Lifecycle: instantiate, initialization, reset, terminate"/>
  <logCategory name="logAll" description="Every call"/>

  <!-- Design parameters -->
  <variable name="z1" causality="parameter" variability="fixed" type="Real" start="1" unit="rad/s" min="0" positive="true" description="First PID zero: C(s) = K_n (s + z1)(s + z2)/(s (s + N))"/>
  <variable name="z2" causality="parameter" variability="fixed" type="Real" start="5" unit="rad/s" min="0" positive="true" description="Second PID zero"/>
  <variable name="N" causality="parameter" variability="fixed" type="Real" start="2000" unit="rad/s" min="0" positive="true" description="Derivative filter pole of both PIDs"/>
  <variable name="w_c1" causality="parameter" variability="fixed" type="Real" start="200" unit="rad/s" min="0" positive="true" description="Crossover of loop 1: |G C| = 1 there (u1 from x_b on G11)"/>
  <variable name="w_c2" causality="parameter" variability="fixed" type="Real" start="200" unit="rad/s" min="0" positive="true" description="Crossover of loop 2 (u2 from phi on G22)"/>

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
  <variable name="u1" causality="output" variability="continuous" type="Real" unit="N" dependsOn="x_b x_b_ref" description="Front actuator force, connect to the HalfCar input u1"/>
  <variable name="u2" causality="output" variability="continuous" type="Real" unit="N" dependsOn="phi phi_ref" description="Rear actuator force, connect to the HalfCar input u2"/>

  <!-- Results of the design -->
  <variable name="P1" causality="calculatedParameter" variability="fixed" type="Real" unit="N/m" description="Loop 1 (u1 from x_b): proportional gain P of P + I/s + D N s/(s + N)"/>
  <variable name="I1" causality="calculatedParameter" variability="fixed" type="Real" unit="N/(m.s)" description="Loop 1 (u1 from x_b): integral gain I"/>
  <variable name="D1" causality="calculatedParameter" variability="fixed" type="Real" unit="N.s/m" description="Loop 1 (u1 from x_b): derivative gain D"/>
  <variable name="N1" causality="calculatedParameter" variability="fixed" type="Real" unit="rad/s" description="Loop 1 (u1 from x_b): derivative filter N"/>
  <variable name="phase_margin1" causality="calculatedParameter" variability="fixed" type="Real" description="Loop 1 (u1 from x_b): phase margin of the SISO design loop at its crossover, degrees"/>
  <variable name="P2" causality="calculatedParameter" variability="fixed" type="Real" unit="N/rad" description="Loop 2 (u2 from phi): proportional gain P of P + I/s + D N s/(s + N)"/>
  <variable name="I2" causality="calculatedParameter" variability="fixed" type="Real" unit="N/(rad.s)" description="Loop 2 (u2 from phi): integral gain I"/>
  <variable name="D2" causality="calculatedParameter" variability="fixed" type="Real" unit="N.s/rad" description="Loop 2 (u2 from phi): derivative gain D"/>
  <variable name="N2" causality="calculatedParameter" variability="fixed" type="Real" unit="rad/s" description="Loop 2 (u2 from phi): derivative filter N"/>
  <variable name="phase_margin2" causality="calculatedParameter" variability="fixed" type="Real" description="Loop 2 (u2 from phi): phase margin of the SISO design loop at its crossover, degrees"/>
  <variable name="controller_order" causality="calculatedParameter" variability="fixed" type="Integer" description="Number of states of the controller as realized in this FMU"/>
  <variable name="closed_loop_slowest_pole" causality="calculatedParameter" variability="fixed" type="Real" unit="1/s" description="Real part of the slowest pole (largest real part) of the continuous-time closed loop of this controller and the linear plant with the parameters above; negative: stable"/>
  <variable name="wheel_hop_pole_real" causality="calculatedParameter" variability="fixed" type="Real" unit="1/s" description="Real part of the closed-loop pole nearest +47.9j (the front wheel on its tyre, the plant's transmission zero sqrt(k_tf/m_wf))"/>
  <variable name="wheel_hop_pole_imag" causality="calculatedParameter" variability="fixed" type="Real" unit="rad/s" description="Imaginary part of the closed-loop pole nearest +47.9j"/>
  <variable name="wheel_hop_damping" causality="calculatedParameter" variability="fixed" type="Real" unit="1" description="Damping ratio -Re/|p| of the closed-loop pole nearest +47.9j"/>

  <!-- Controller states (Model Exchange): x_c of the design, in its order. -->
  <variable name="xc_1" causality="local" variability="continuous" type="Real" state="true" description="Controller state 1 of 4 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_2" causality="local" variability="continuous" type="Real" state="true" description="Controller state 2 of 4 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_3" causality="local" variability="continuous" type="Real" state="true" description="Controller state 3 of 4 (mixed units: see the design in docs/DESIGNS.md)"/>
  <variable name="xc_4" causality="local" variability="continuous" type="Real" state="true" description="Controller state 4 of 4 (mixed units: see the design in docs/DESIGNS.md)"/>
</fmu>
