//! Contact detection between a held polyhedron and its environment.
