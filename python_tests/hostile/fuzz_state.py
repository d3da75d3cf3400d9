"""The fuzzer's FMU-state moves (get, set, free, serialize/deserialize), FMI 2.0 and FMI 3.0 alike
(the functions under their neutral names, versions.py). The fuzzer (fuzz.py) mixes in
`FmuStateMoves`; `expect`, `record` and `fmu` are its own."""
from __future__ import annotations

from ctypes import byref, c_size_t, c_void_p

from hostile import fmi
from hostile.fmi import OK, ERROR, sname


class Violation(Exception):
    pass


class FmuStateMoves:
    def state_fn(self, name):
        """get, set, free, size, serialize, deserialize: the version's function."""
        return self.fmu.fn({"get": "get_state", "set": "set_state", "free": "free_state", "size": "state_size",
                            "serialize": "serialize", "deserialize": "deserialize"}[name])

    def free_of_null_must_succeed_or_fail(self, m) -> bool:
        """Whether fmiFreeFMUState(&NULL) must return OK or Error (not Warning/Discard/Fatal)."""
        fn = self.state_fn("free")
        return self.fmu.table.legal(fn, m.state, m.event_mode_used) and not self.capability_refused(fn)

    def state_get(self, rng, inst, m, handles, log):
        fn = self.state_fn("get")
        r = rng.random()
        if r < 0.05:
            s = inst.call(fn, None)
            self.record(fn, s, log, f"{fn}(NULL)")
            self.expect(fn, m, s, False)
            return
        reuse = handles and r < 0.3
        h = rng.choice(handles)[0] if reuse else c_void_p()
        s = inst.call(fn, byref(h))
        self.record(fn, s, log, f"{fn}({'existing' if reuse else 'new'})")
        if self.expect(fn, m, s, True):
            if reuse:
                for pair in handles:
                    if pair[0] is h:
                        pair[1] = m.snapshot()
            else:
                if not h.value:
                    raise Violation(f"{fn} returned OK and a NULL state")
                handles.append([h, m.snapshot()])

    def state_set(self, rng, inst, m, handles, log):
        fn = self.state_fn("set")
        if not handles or rng.random() < 0.1:
            s = inst.call(fn, None)
            self.record(fn, s, log, f"{fn}(NULL)")
            self.expect(fn, m, s, False)
            return
        h, snap = rng.choice(handles)
        s = inst.call(fn, h)
        self.record(fn, s, log, f"{fn}(state of {snap['state']} t={snap['time']})")
        # A state the FMU saved is one it restores (probe own_state_restorable).
        if self.expect(fn, m, s, True):
            m.restore(snap)

    def state_free(self, rng, inst, m, handles, log):
        fn = self.state_fn("free")
        if not handles or rng.random() < 0.15:
            s = inst.call(fn, byref(c_void_p()))
            self.record(fn, s, log, f"{fn}(&NULL)")
            if self.free_of_null_must_succeed_or_fail(m) and s not in (OK, ERROR):
                raise Violation(f"{fn}(&NULL) returned {sname(s)}")
            return
        i = rng.randrange(len(handles))
        h, _ = handles[i]
        s = inst.call(fn, byref(h))
        self.record(fn, s, log, fn)
        if self.expect(fn, m, s, True):
            if h.value:
                raise Violation(f"{fn} OK but the state pointer was not set to NULL")
            handles.pop(i)

    def state_serialize(self, rng, inst, m, handles, log):
        """Size + serialize + deserialize (maybe of a damaged copy)."""
        size_fn, serialize_fn, deserialize_fn = (self.state_fn(k) for k in ("size", "serialize", "deserialize"))
        if not handles:
            size = c_size_t(0)
            s = inst.call(size_fn, None, byref(size))
            self.record(size_fn, s, log, f"{size_fn}(NULL)")
            self.expect(size_fn, m, s, False)
            blob = bytes(rng.randrange(256) for _ in range(rng.randint(0, 64)))
            ds, h2 = inst.deserialize(blob)
            self.record(deserialize_fn, ds, log, f"{deserialize_fn}(random {len(blob)} bytes)")
            self.expect(deserialize_fn, m, ds, False)
            if ds == OK and h2.value:
                inst.free_fmu_state(h2)
            return
        h, snap = rng.choice(handles)
        size = c_size_t(0)
        s = inst.call(size_fn, h, byref(size))
        self.record(size_fn, s, log, size_fn)
        if not self.expect(size_fn, m, s, True):
            return
        n = size.value
        buf = (fmi.BYTE * max(n, 1))()
        wrong = rng.random() < 0.1
        s = inst.call(serialize_fn, h, buf, n - 1 if wrong and n else n)
        self.record(serialize_fn, s, log, f"{serialize_fn}(size={'n-1' if wrong else 'n'})")
        if not self.expect(serialize_fn, m, s, not wrong):
            return
        blob = bytes(buf)[:n]
        damaged = rng.random() < 0.3
        if damaged:
            b = bytearray(blob)
            how = rng.choice(["truncate", "flip", "extend"])
            if how == "truncate":
                b = b[:rng.randrange(len(b))]
            elif how == "flip":
                i = rng.randrange(len(b))
                b[i] ^= 1 << rng.randrange(8)
            else:
                b += bytes([rng.randrange(256)])
            blob = bytes(b)
        ds, h2 = inst.deserialize(blob)
        self.record(deserialize_fn, ds, log, f"{deserialize_fn}({'damaged' if damaged else 'intact'})")
        if self.expect(deserialize_fn, m, ds, not damaged):
            if not h2.value:
                raise Violation(f"{deserialize_fn} OK and a NULL state")
            handles.append([h2, dict(snap)])
        elif ds == OK and h2.value:
            inst.free_fmu_state(h2)
