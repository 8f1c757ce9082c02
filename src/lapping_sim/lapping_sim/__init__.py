"""Ultrasonic lapping rig emulator for spiral bevel gears."""
