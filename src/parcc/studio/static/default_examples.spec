# The studio's default truth specification: the pre-generated demonstrations
# D_I (src/parcc/studio/static/default_examples.json) all satisfy it.
# Every object is inside the box.
DR_N(R, WallS)
DR_S(R, WallN)
DR_E(R, WallW)
DR_W(R, WallE)
DR_N(G, WallS)
DR_S(G, WallN)
DR_E(G, WallW)
DR_W(G, WallE)
DR_N(B, WallS)
DR_S(B, WallN)
DR_E(B, WallW)
DR_W(B, WallE)
# Reds hang from the north wall, or from another red.
EC_S(R, WallN) | EC_S(R, R)
# Greens stand on the south wall, or on another green.
EC_N(G, WallS) | EC_N(G, G)
# Blues lean on the east wall, or on another blue.
EC_W(B, WallE) | EC_W(B, B)
