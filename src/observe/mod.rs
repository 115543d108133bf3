//! Demonstrations: scene files, trajectories and pose lists, read into per-frame relative poses.
