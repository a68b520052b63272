"""torchrun, usable with Debian's torch 1.13 on Python 3.11.

There, torchrun's parsing of --redirects/--tee (Std.from_str) looks members up
by iterating the Std flag enum, which on Python 3.11 skips NONE (0) and ALL
(3), so the default "0" becomes None and every launch dies with
"'NoneType' object has no attribute 'get'". This replaces that parser when
(and only when) it is broken, then runs the real torchrun:

    python3 -m models.torchrun --nproc_per_node 2 -m models.train ...
"""
import re

from torch.distributed.elastic.multiprocessing import api


def from_str(cls, vm):
    if re.match(api._VALUE_REGEX, vm):
        return cls(int(vm))
    if re.match(api._MAPPING_REGEX, vm):
        return {int(i): cls(int(v)) for i, v in (m.split(":") for m in vm.split(","))}
    raise ValueError(f"{vm} does not match: {api._VALUE_REGEX} or {api._MAPPING_REGEX}")


def patch():
    if api.Std.from_str("0") is None:
        api.Std.from_str = classmethod(from_str)


if __name__ == "__main__":
    patch()
    from torch.distributed.run import main
    main()
