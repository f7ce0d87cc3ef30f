# placeholder until the test suite lands
