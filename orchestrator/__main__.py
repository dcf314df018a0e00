from .app.cli import main
from .leave import entry

entry(main)
