"""The paper's quantitative statements (its Section 3), as data.

Each entry quotes the paper exactly as printed (typeset minus signs and exponents written in ASCII:
"4.5e - 7" is printed "4.5e − 7", "8.1 × 10^-7" is printed "8.1 × 10⁻⁷") and carries the value in SI
units that the study compares with. Nothing here is computed or adjusted.
"""

from __future__ import annotations

from typing import Any, NamedTuple


class PaperValue(NamedTuple):
    """One statement of the paper: where it is, its words, and its value."""

    figure: str  # the figure it describes, e.g. "8"
    section: str  # e.g. "3.2.1"
    quote: str  # the paper's words, as printed
    value: Any  # float [unit], (low, high), a line label, or (label, amplitude)
    unit: str


PAPER: dict[str, PaperValue] = {
    # 3.1 Model validation
    "fig5.vc_lines": PaperValue(
        "5",
        "3.1.1",
        "it is easy to find the VC frequency and 2, 3 VC frequency",
        ("Nf_cage", "2Nf_cage", "3Nf_cage"),
        "-",
    ),
    "fig6.band": PaperValue(
        "6",
        "3.1.2",
        "the rotor system has multiple solutions in the region of (1480, 1550) rad/s",
        (1480.0, 1550.0),
        "rad/s",
    ),
    # 3.2.1 Effects of rotating speed (Figs. 7-9)
    "fig7.top_50": PaperValue(
        "7",
        "3.2.1",
        "When the speed is at 50 rad/s, the maximum frequency is 4f_i + f (4.5e - 7 m)",
        ("4f_i+f", 4.5e-7),
        "m",
    ),
    "fig7.top_250": PaperValue(
        "7",
        "3.2.1",
        "the maximum frequency became f_i (1.01e - 6 m) at 250 rad/s",
        ("f_i", 1.01e-6),
        "m",
    ),
    "fig7.order_down": PaperValue(
        "7",
        "3.2.1",
        "with the increasing of speed, ... the maximum frequency moved to low frequency",
        "down",
        "-",
    ),
    "fig7.amplitude_up": PaperValue(
        "7", "3.2.1", "the amplitude of the maximum frequency had great increasing", "up", "-"
    ),
    "fig8.fundamental": PaperValue(
        "8",
        "3.3.2",
        "the amplitude at the fundamental frequency ... 2.2 × 10^-7 m (shown in Figure 7(b))",
        2.2e-7,
        "m",
    ),
    "fig8.top": PaperValue(
        "8", "3.2.1", "the maximum amplitude at 2f_i + f (8.1 × 10^-7 m)", ("2f_i+f", 8.1e-7), "m"
    ),
    "fig8.top_to_fundamental": PaperValue(
        "8", "3.2.1", "is nearly four times that at the fundamental frequency", 4.0, "-"
    ),
    "fig8.above_fundamental": PaperValue(
        "8",
        "3.2.1",
        "the dominant peaks at 2f_i, 2f_i + f and 2f_i + 2f are much higher than that "
        "at the fundamental frequency. In addition, the amplitudes at 3f_i - f and 2f_i - f are "
        "also greater than that at the fundamental frequency",
        ("2f_i", "2f_i+2f", "3f_i-f", "2f_i-f"),
        "-",
    ),
    "fig9.top": PaperValue(
        "9",
        "3.2.1",
        "The maximum amplitude is nearly 7.9e - 7 m at 2f_i - 2f",
        ("2f_i-2f", 7.9e-7),
        "m",
    ),
    "fig9.dominant": PaperValue(
        "9",
        "3.2.1",
        "three dominant frequency components can be found which are 2f_i - 2f, "
        "f_i + 2f, and 2f_i - f",
        ("2f_i-2f", "f_i+2f", "2f_i-f"),
        "-",
    ),
    # 3.2.2 Effects of defect width (Figs. 10, 11)
    "fig10.top": PaperValue(
        "10",
        "3.2.2",
        "the maximum frequency is 2f_i + f no matter how width changed",
        "2f_i+f",
        "-",
    ),
    "fig10.growth": PaperValue(
        "10",
        "3.2.2",
        "the amplitude of 2f_i + f is increased from 3.87e - 7 m to 1.381e - 6 m",
        (3.87e-7, 1.381e-6),
        "m",
    ),
    "fig11.top": PaperValue(
        "11",
        "3.2.2",
        "the same phenomenon is found, only the maximum frequency is 2f_i - 2f",
        "2f_i-2f",
        "-",
    ),
    "fig11.growth": PaperValue(
        "11",
        "3.2.2",
        "it increased from 3.67e - 7 m (at 0.5e - 3 m) to 1.569e - 6 m (at 2.5e - 3 m)",
        (3.67e-7, 1.569e-6),
        "m",
    ),
    # 3.3.1 SFD on the healthy bearing A (Figs. 12, 13) against no SFD (Fig. 8)
    "fig12.fundamental": PaperValue(
        "12",
        "3.3.1",
        "the amplitude of the fundamental frequency does not change",
        "unchanged",
        "-",
    ),
    "fig12.2f_i+f": PaperValue(
        "12",
        "3.3.1",
        "the amplitude at 2f_i + f decreased from 8.1 × 10^-7 m to 6.7 × 10^-7 m",
        (8.1e-7, 6.7e-7),
        "m",
    ),
    "fig12.2f_i": PaperValue(
        "12",
        "3.3.1",
        "that at 2f_i decreased from 5.3 × 10^-7 m to 4.8 × 10^-7 m",
        (5.3e-7, 4.8e-7),
        "m",
    ),
    "fig12.2f_i+2f": PaperValue(
        "12",
        "3.3.1",
        "that at 2f_i + 2f decreased from 6.6 × 10^-7 m to 5.3 × 10^-7 m",
        (6.6e-7, 5.3e-7),
        "m",
    ),
    "fig12.top": PaperValue(
        "12", "3.3.1", "the maximum frequency still locates at 2f_i + f", "2f_i+f", "-"
    ),
    # 3.3.2 SFD on the faulty bearing B (Figs. 14, 15)
    "fig14.fundamental": PaperValue(
        "14",
        "3.3.2",
        "the amplitude at the fundamental frequency declines from 2.2 × 10^-7 m "
        "(shown in Figure 7(b)) to 1.5 × 10^-7 m",
        (2.2e-7, 1.5e-7),
        "m",
    ),
    "fig14.2f_i+f": PaperValue(
        "14", "3.3.2", "from 8.1 × 10^-7 m to 1.52 × 10^-7 m at 2f_i + f", (8.1e-7, 1.52e-7), "m"
    ),
    "fig14.2f_i": PaperValue(
        "14", "3.3.2", "from 5.3 × 10^-7 m to 1.9 × 10^-7 m at 2f_i", (5.3e-7, 1.9e-7), "m"
    ),
    "fig14.2f_i+2f": PaperValue(
        "14", "3.3.2", "from 6.6 × 10^-7 m to 6.5 × 10^-8 m at 2f_i + 2f", (6.6e-7, 6.5e-8), "m"
    ),
    "fig14.top": PaperValue("14", "3.3.2", "dominant frequency shifts to 2f_i", "2f_i", "-"),
    "fig15.f_i+f": PaperValue(
        "15", "3.3.2", "from 1.04 × 10^-6 m to 1.02 × 10^-7 m at f_i + f", (1.04e-6, 1.02e-7), "m"
    ),
    "fig15.f_i": PaperValue(
        "15", "3.3.2", "from 5.3 × 10^-7 m to 2.01 × 10^-7 m at f_i", (5.3e-7, 2.01e-7), "m"
    ),
    "fig15.below_fundamental": PaperValue(
        "15",
        "3.3.2",
        "the amplitudes at fault characteristic frequencies are even smaller than "
        "that of the fundamental frequency",
        "below",
        "-",
    ),
    # 3.4.1 Time-frequency analysis (Fig. 16)
    "fig16.energy_100": PaperValue(
        "16",
        "3.4.1",
        "the energy of the signal concentrates around the 10x fundamental frequency",
        10.0,
        "x f",
    ),
    "fig16.energy_150": PaperValue(
        "16",
        "3.4.1",
        "the system energy centralizes at the fundamental frequency and between 5 and "
        "10x fundamental frequency",
        (5.0, 10.0),
        "x f",
    ),
    "fig16.energy_200": PaperValue(
        "16",
        "3.4.1",
        "in Figure 16(c) the energy centralizes at 5x fundamental frequency",
        5.0,
        "x f",
    ),
    # 4. Conclusions
    "conclusion3": PaperValue(
        "concl. 3",
        "4",
        "The vibration magnitudes of the rotor system show a slight decrease when "
        "the SFD is mounted on the unfaulted bearing while it is reduced significantly with the "
        "SFD "
        "mounted on the faulted bearing",
        "A slight, B large",
        "-",
    ),
}
