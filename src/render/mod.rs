//! The raycaster: camera, marching, integrators, transfer function, shading, tiles, film. Being written.
