#!/usr/bin/env python3
"""An independent CycloneDDS participant playing the G1 for physhsi's interoperability test.

It publishes unitree_hg LowState_ on rt/lowstate (with the robot's CRC), subscribes to
rt/lowcmd, checks the CRC of every LowCmd_ it receives with its own implementation of
Unitree's crc32_core over the SDK's packed layout, and prints one JSON line with what it saw.
Exit status 0 when at least --need commands arrived with a valid CRC and the expected
content (motor k: mode 1, q = 0.01 k, kp = 100 + k, kd = 2 for k < 29), 1 otherwise.

Needs the `cyclonedds` Python package (pip install cyclonedds). Talks on the loopback
interface only (CYCLONEDDS_URI is set below, multicast confined to lo).
"""
import argparse
import json
import os
import struct
import sys
import time
from dataclasses import dataclass, field

LOOPBACK_CONFIG = """<CycloneDDS><Domain id="any"><General>
<Interfaces><NetworkInterface name="lo" multicast="true"/></Interfaces>
</General></Domain></CycloneDDS>"""
os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK_CONFIG)

from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import array, int16, uint8, uint32, float32  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


@dataclass
class MotorCmd_(IdlStruct, typename="unitree_hg.msg.dds_.MotorCmd_"):
    mode: uint8
    q: float32
    dq: float32
    tau: float32
    kp: float32
    kd: float32
    reserve: uint32


@dataclass
class LowCmd_(IdlStruct, typename="unitree_hg.msg.dds_.LowCmd_"):
    mode_pr: uint8
    mode_machine: uint8
    motor_cmd: array[MotorCmd_, 35]
    reserve: array[uint32, 4]
    crc: uint32


@dataclass
class IMUState_(IdlStruct, typename="unitree_hg.msg.dds_.IMUState_"):
    quaternion: array[float32, 4]
    gyroscope: array[float32, 3]
    accelerometer: array[float32, 3]
    rpy: array[float32, 3]
    temperature: int16


@dataclass
class MotorState_(IdlStruct, typename="unitree_hg.msg.dds_.MotorState_"):
    mode: uint8
    q: float32
    dq: float32
    ddq: float32
    tau_est: float32
    temperature: array[int16, 2]
    vol: float32
    sensor: array[uint32, 2]
    motorstate: uint32
    reserve: array[uint32, 4]


@dataclass
class LowState_(IdlStruct, typename="unitree_hg.msg.dds_.LowState_"):
    version: array[uint32, 2]
    mode_pr: uint8
    mode_machine: uint8
    tick: uint32
    imu_state: IMUState_
    motor_state: array[MotorState_, 35]
    wireless_remote: array[uint8, 40]
    reserve: array[uint32, 4]
    crc: uint32


def crc32_core(words):
    crc = 0xFFFFFFFF
    for data in words:
        bit = 1 << 31
        for _ in range(32):
            crc = ((crc << 1) ^ 0x04C11DB7) & 0xFFFFFFFF if crc & 0x80000000 else (crc << 1) & 0xFFFFFFFF
            if data & bit:
                crc ^= 0x04C11DB7
            bit >>= 1
    return crc


def packed_crc(fmt, values):
    raw = struct.pack(fmt, *values)
    words = struct.unpack("<%dI" % (len(raw) // 4), raw)
    return crc32_core(words[:-1])


def low_cmd_crc(m):
    values = [m.mode_pr, m.mode_machine]
    for c in m.motor_cmd:
        values += [c.mode, c.q, c.dq, c.tau, c.kp, c.kd, c.reserve]
    values += list(m.reserve) + [m.crc]
    return packed_crc("<2B2x" + "B3x5fI" * 35 + "5I", values)


def low_state_crc(m):
    imu = m.imu_state
    values = list(m.version) + [m.mode_pr, m.mode_machine, m.tick]
    values += list(imu.quaternion) + list(imu.gyroscope) + list(imu.accelerometer) + list(imu.rpy)
    values.append(imu.temperature)
    for s in m.motor_state:
        values += [s.mode, s.q, s.dq, s.ddq, s.tau_est] + list(s.temperature) + [s.vol]
        values += list(s.sensor) + [s.motorstate] + list(s.reserve)
    values += list(m.wireless_remote) + list(m.reserve) + [m.crc]
    return packed_crc("<2I2B2xI" + "13fh2x" + "B3x4f2hf7I" * 35 + "40B5I", values)


def state_message(tick):
    motors = []
    for k in range(35):
        motors.append(MotorState_(mode=1 if k < 29 else 0, q=0.02 * k if k < 29 else 0.0, dq=0.0, ddq=0.0,
                                  tau_est=0.0, temperature=[30, 30], vol=48.0, sensor=[0, 0], motorstate=0,
                                  reserve=[0, 0, 0, 0]))
    imu = IMUState_(quaternion=[1.0, 0.0, 0.0, 0.0], gyroscope=[0.0, 0.0, 0.1], accelerometer=[0.0, 0.0, 9.81],
                    rpy=[0.0, 0.0, 0.0], temperature=40)
    m = LowState_(version=[1, 0], mode_pr=0, mode_machine=5, tick=tick, imu_state=imu, motor_state=motors,
                  wireless_remote=[0] * 40, reserve=[0, 0, 0, 0], crc=0)
    m.crc = low_state_crc(m)
    return m


def expected_content(m):
    for k in range(29):
        c = m.motor_cmd[k]
        if c.mode != 1 or abs(c.q - 0.01 * k) > 1e-6 or abs(c.kp - (100.0 + k)) > 1e-4 or abs(c.kd - 2.0) > 1e-6:
            return False
    return m.mode_machine == 5 and all(m.motor_cmd[k].mode == 0 for k in range(29, 35))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--domain", type=int, default=42)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--need", type=int, default=20)
    ap.add_argument("--rate", type=float, default=200.0)
    a = ap.parse_args()
    dp = DomainParticipant(a.domain)
    writer = DataWriter(dp, Topic(dp, "rt/lowstate", LowState_))
    reader = DataReader(dp, Topic(dp, "rt/lowcmd", LowCmd_))
    seen = {"commands": 0, "crc_ok": 0, "crc_bad": 0, "content_ok": 0, "states_sent": 0}
    start = time.monotonic()
    tick = 0
    while time.monotonic() - start < a.seconds and seen["content_ok"] < a.need:
        writer.write(state_message(tick))
        seen["states_sent"] += 1
        tick += 5
        for m in reader.take(N=64):
            seen["commands"] += 1
            if low_cmd_crc(m) == m.crc:
                seen["crc_ok"] += 1
                if expected_content(m):
                    seen["content_ok"] += 1
            else:
                seen["crc_bad"] += 1
        time.sleep(1.0 / a.rate)
    seen["ok"] = seen["content_ok"] >= a.need and seen["crc_bad"] == 0
    print(json.dumps(seen), flush=True)
    sys.exit(0 if seen["ok"] else 1)


if __name__ == "__main__":
    main()
