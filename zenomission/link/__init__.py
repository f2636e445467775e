"""Links to vehicles. The only package that imports pymavlink."""
