"""The feedforward executor: winch commands from the nominal model along a planned reference
(pure numpy, no pybullet)."""
