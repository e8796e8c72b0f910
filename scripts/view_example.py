"""Look at an arm in the browser: load it, start a viewer, print the page's URL.

Run ``python scripts/view_example.py`` and open the printed URL; press Ctrl-C to stop.
The same from the command line: ``offsetik view hsr_br606``.
"""

import offsetik
from offsetik.viewer import Viewer


def main() -> None:
    viewer = Viewer(offsetik.load("hsr_br606"))  # starts a meshcat server
    viewer.show([0.3, 1.2, -0.5, 0.2, 0.8, 0.1])  # joint angles, radians
    print(viewer.url, flush=True)
    viewer.serve_forever()  # until Ctrl-C, then the server stops


if __name__ == "__main__":
    main()
