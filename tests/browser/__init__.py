"""Browser tests and screenshots of the dashboard in real headless Chromium."""
