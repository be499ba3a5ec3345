//! Wheel slip and attitude-correction perturbations of the pushing robot.
