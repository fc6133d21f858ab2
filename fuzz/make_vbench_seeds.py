#!/usr/bin/env python3
# fuzz/make_vbench_seeds.py -- writes the seed inputs of fuzz_vbench (format: fuzz/fuzz_vbench.c) on the
# default register map: command block at 0-7 (u_fan, u_pump, Q_heater,
# poppets, duty_fan, duty_pump, seq as u32), inject at 16.
import os, struct
here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "seeds", "vbench")

def rec(client, pdu, dt=0, gone=False):
    return bytes([client | (4 if gone else 0) | (dt << 3), len(pdu)]) + pdu

def block(u_fan=5000, u_pump=5000, q=12000, pop=5, df=10000, dp=10000, seq=1):
    return struct.pack(">HHHHHHHI", u_fan, u_pump, q, pop, df, dp, seq >> 16, seq & 0xffff)[:16]

def fc16(addr, regs):
    return struct.pack(">BHHB", 16, addr, len(regs) // 2, len(regs)) + regs

def fc3(addr, n): return struct.pack(">BHH", 3, addr, n)
def fc4(addr, n): return struct.pack(">BHH", 4, addr, n)
def fc6(addr, v): return struct.pack(">BHH", 6, addr, v)
def fc23(raddr, rn, waddr, regs):
    return struct.pack(">BHHHHB", 23, raddr, rn, waddr, len(regs) // 2, len(regs)) + regs

seeds = {
    "command_and_read": rec(0, fc16(0, block())) + rec(0, fc3(0, 8)) + rec(0, fc4(0, 13)),
    "second_writer": rec(0, fc16(0, block())) + rec(1, fc16(0, block(q=60000))) + rec(1, fc3(0, 17)),
    "watchdog_reset": rec(0, fc16(0, block())) + rec(0, fc16(0, block(seq=2)), dt=31)
        + rec(0, fc6(16, 0x8000), dt=4) + rec(0, fc16(0, block(seq=3))) + rec(0, fc3(0, 8), dt=20),
    "writes_refused": rec(0, fc23(0, 8, 0, block())) + rec(0, fc6(1000, 1))
        + rec(0, fc16(2, struct.pack(">H", 65535))) + rec(2, fc16(0, block(q=65535)))
        + rec(3, fc16(16, struct.pack(">H", 3))),
    "owner_leaves": rec(0, fc16(0, block())) + rec(0, fc3(0, 1), gone=True) + rec(2, fc16(0, block(seq=2))),
}
for name, data in seeds.items():
    with open(os.path.join(here, name), "wb") as f:
        f.write(data)
