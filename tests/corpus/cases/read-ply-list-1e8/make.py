# A 193-byte binary PLY declaring 10^8 vertices with a list property (20 s, 2 GB before).
open("list.ply", "wb").write(
    b"ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\n"
    b"property float y\nproperty float z\nproperty list uchar int extra\nend_header\n"
    + bytes(40))
