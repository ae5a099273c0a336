"""Control: the laws (Eq 8 PD, Eq 19–21 compensators, Eq 5 feedforward, ``Controller``) and the linear closed loop (A, B, C, D, critical gains, margins)."""
