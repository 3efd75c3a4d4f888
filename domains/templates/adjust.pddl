; adjust: a knob adjusts a parameter of X, (adjusts K X). Rotating the knob
; changes the setting; for a burner it lights or puts out the flame. A
; button of a held remote adjusts X from where X is in view.
(define (domain momagraph-adjust)
  (:requirements :strips :typing)
  (:types agent place item - object
          portable fixed - item)
  (:constants robot - agent)
  (:predicates
    (at ?a - agent ?p - place)
    (located ?x - item ?p - place)
    (hand-free ?a - agent)
    (holding ?a - agent ?x - item)
    (adjusts ?k - item ?x - item)
    (in-view ?d - item ?p - place)
    (adjusted ?x - item)
    (lit ?b - item)
    (unlit ?b - item))
  ; rotate-knob (skill: rotate)
  (:action rotate-knob
    :parameters (?k - fixed ?x - item ?p - place)
    :precondition (and (adjusts ?k ?x) (located ?k ?p) (at robot ?p) (hand-free robot))
    :effect (adjusted ?x))
  ; remote-adjust (skill: press): press a button of a held remote at X
  (:action remote-adjust
    :parameters (?r - portable ?x - item ?p - place)
    :precondition (and (adjusts ?r ?x) (holding robot ?r) (at robot ?p) (in-view ?x ?p))
    :effect (adjusted ?x))
  ; light-burner (skill: rotate)
  (:action light-burner
    :parameters (?k - fixed ?b - item ?p - place)
    :precondition (and (adjusts ?k ?b) (located ?k ?p) (at robot ?p) (hand-free robot) (unlit ?b))
    :effect (and (lit ?b) (not (unlit ?b))))
  ; extinguish-burner (skill: rotate)
  (:action extinguish-burner
    :parameters (?k - fixed ?b - item ?p - place)
    :precondition (and (adjusts ?k ?b) (located ?k ?p) (at robot ?p) (hand-free robot) (lit ?b))
    :effect (and (unlit ?b) (not (lit ?b)))))
