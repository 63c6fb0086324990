"""buffet: wind buffeting and flutter of long-span bridges, a frequency-domain solver and a time-domain simulator on
one set of definitions."""
