"""Peak memory of a benchmark child process."""

import resource


def peak_rss_mb() -> float:
    """Peak resident set [MB] of this process image: VmHWM, which starts afresh at exec (unlike
    ``ru_maxrss``, which keeps the forking parent's size: a 2.3 GB parent made a 0.6 GB child
    read 2.3 GB)."""
    try:
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
