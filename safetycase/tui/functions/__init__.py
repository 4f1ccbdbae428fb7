"""The Safety functions screen: PLr against PL achieved per SF, and the records edited."""
