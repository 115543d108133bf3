//! Degrees of freedom of a contact set: cone dimensions, ranks and the paper's indices.
