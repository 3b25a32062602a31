"""jaxrotor: differentiable rotor / ball-bearing / squeeze-film-damper simulation in JAX."""
