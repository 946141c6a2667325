# general formulas: one sentence per top-level conjunct
!(EC_N(O, O) | EC_S(O, O))
DR_E(C, O) | (EC_N(O, C) & !EC_N(C, C))
(DR_N(A, B) & DR_S(A, C)) | !(DR_N(A, B) | EC_N(A, C))
!(DR_W(A, B) & EC_E(B, A))
