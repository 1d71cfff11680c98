#!/usr/bin/env python3
"""Writes the package's /etc/nurse/config.toml (every key, commented out) to the path given,
from the one list of keys there is: the example in crates/app/src/config/mod.rs's module doc (a unit test
keeps that example complete and accepted)."""
import pathlib
import sys

HEADER = """\
# nurse-ctl's configuration at the device (/etc/nurse/config.toml), read by nurse.service.
# Every key is optional: what is left out (everything, as shipped) keeps the prototype's value,
# which is the value shown. Remove the '#' in front of a section's name and of a key to change
# it, then `systemctl restart nurse`; an unknown key or a value out of its range stops the
# service with one line naming it (`journalctl -u nurse`). The file is readable by the service's
# group only: [clinic] url holds the device's password. An upgrade keeps your changes.
# Every key: /usr/share/doc/nurse/docs/cli.md ("The configuration file") and clinic.md.
#
# The port is given by the service (--port /dev/nurse-bus, the udev rule's name for the
# adapter); [device] port is for commands run by hand without --port.
"""


def main() -> None:
    root = pathlib.Path(__file__).resolve().parent.parent
    source = (root / "crates/app/src/config/mod.rs").read_text().splitlines()
    start = source.index("//! ```toml") + 1
    end = source.index("//! ```", start)
    out = [HEADER]
    for line in source[start:end]:
        text = line[4:] if line.startswith("//! ") else line[3:]
        if not text.strip():
            out.append("")
        elif text.startswith("["):
            out.append("\n#" + text)
        elif text.startswith(" "):
            out.append("#" + text)
        else:
            out.append("# " + text)
    pathlib.Path(sys.argv[1]).write_text("\n".join(out).replace("\n\n\n", "\n\n") + "\n")


if __name__ == "__main__":
    main()
