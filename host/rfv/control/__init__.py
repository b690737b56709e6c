"""Closed-loop rolling control (paper Sec. 6.1): airframe and control allocation, coefficient
bounds and sliding-mode gains, the firmware's generated control constants, reference
trajectories of the flat outputs (paper Sec. 3). The controller itself runs in the firmware core
(firmware/core/src/controller.cpp); docs/control.md describes the whole loop."""
