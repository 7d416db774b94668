"""Quadrotor control: hover linearization, rotor allocation and the linear MPC (pure numpy/scipy/osqp)."""
