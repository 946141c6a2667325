# three O stacked in a column, C to the east
EC_N(O, O) | EC_S(O, O)
DR_E(C, O)
DR_E(C, O) | EC_N(O, C)
!EC_W(C, C)
