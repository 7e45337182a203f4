//! Robot description, kinematics and floating-base multibody dynamics of an aerial manipulator.
