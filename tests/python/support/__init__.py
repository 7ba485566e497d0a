"""What the tests in tests/python share; no test module imports another.

- fmi: the process-wide log recorder and callbacks, FMU2Slave instances, the references of tests/reference/;
- cosim: the sequential (Gauss-Seidel) co-simulation master of HalfCar and a controller, the main job's figures;
- jacobi: the same loop in the order of a parallel (Jacobi) master (fmpy's SSP master, libcosim);
- jacobian: the dependency structure of an FMU measured through its C ABI;
- model_exchange: Model Exchange instances and the plant with a controller integrated by solve_ivp;
- controllers: the controller FMUs, their measured communication steps, deviations from the references;
- loops: the short bump scenario of the SSP and libcosim tests;
- main_job: the `halfcar` binary;
- step_accuracy: a script (not a test) measuring the main job's traces against the references.
"""
