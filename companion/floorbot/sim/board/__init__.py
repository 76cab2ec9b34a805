"""The simulated board: the firmware core in the loop (cffi), the USB cable, and the real
Uno ELF in simavr."""
