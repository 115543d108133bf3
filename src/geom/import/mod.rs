//! Model import: STEP, OBJ and STL files to triangle meshes.
