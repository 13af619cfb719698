"""A linear two-mass oscillator split into two FMUs: the demo and the master's tests.

mass_slave.py     OscillatorMass: mass 1 on a spring to ground, driven by the coupling force.
coupling_slave.py OscillatorCoupling: mass 2 on a spring to ground plus the spring-damper
                  between the masses; its force output depends directly on its inputs.
oscillator.py     the linear equations, their exact step for held inputs, and the
                  monolithic solution the tests compare against.
"""
