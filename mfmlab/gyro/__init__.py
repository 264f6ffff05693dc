"""Internals of the gyro-barge simulator; the public face is ``mfmlab.gyrobarge``.

- ``dynamics``: compiled equations of motion (corrected eqs 100–102) and the RK4 + exp-map loop;
- ``run``: :class:`Run`, the result of a simulation (DataFrame + plots);
- ``stepper``: :class:`BargeStepper`, step-by-step integration for the rig emulator.
"""
