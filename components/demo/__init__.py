"""The platform's proof: a mass–spring–damper held at a set point by a PID controller."""
