//! Per-frame analysis: contacts, pose correction and DOF indices of one frame.
