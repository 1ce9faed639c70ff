"""What the benchmarks share: printing a report and writing it where asked."""


def print_and_write(lines, output=None):
    """The report's lines, printed, and written to `output` (Markdown) if given."""
    text = "\n".join(lines) + "\n"
    print(text)
    if output:
        with open(output, "w") as out:
            out.write(text)
