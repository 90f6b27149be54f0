"""Subprocess side of test_state.py: restore a serialized FMU state in a fresh process and go on.

    python state_helper.py FMU STATE_FILE INPUTS.npy OUTPUTS.npy H INPUT_NAME OUT_NAME...

The FMU is instantiated and initialized with its defaults (no parameter set), then the state
bytes are de-serialized and set, and one step doStep(t_k, H) is made per row (t_k, input_k) of
INPUTS (the same float times as in the original process), setting INPUT_NAME before each step; the named outputs after each step are saved as a float64 array.
"""

import sys
from pathlib import Path

import numpy as np

from knuckle_cosim.fmu import Slave


def main(argv):
    fmu, state_file, in_file, out_file, h, in_name, *out_names = argv
    h = float(h)
    inputs = np.load(in_file)
    s = Slave(fmu, instance_name="restored")
    try:
        s.initialize(0.0, None)
        state = s.fmu.deSerializeFMUstate(Path(state_file).read_bytes())
        s.fmu.setFMUstate(state)
        s.fmu.freeFMUstate(state)
        vr_in = s.vr(in_name)
        vrs = [s.vr(n) for n in out_names]
        out = np.zeros((len(inputs), len(vrs)))
        for k, (t, u) in enumerate(inputs):
            s.fmu.setReal([vr_in], [float(u)])
            s.fmu.doStep(float(t), h)
            out[k] = s.fmu.getReal(vrs)
        np.save(out_file, out)
    finally:
        s.close()


if __name__ == "__main__":
    main(sys.argv[1:])
