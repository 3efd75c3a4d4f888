; pair_with: A goes on or into B, (pairs A B). The robot holds A and stands
; where B is; placing A pairs it with B and frees the hand.
(define (domain momagraph-pair-with)
  (:requirements :strips :typing)
  (:types agent place item - object
          portable fixed - item)
  (:constants robot - agent)
  (:predicates
    (at ?a - agent ?p - place)
    (located ?x - item ?p - place)
    (hand-free ?a - agent)
    (holding ?a - agent ?x - item)
    (pairs ?a - item ?b - item)
    (paired ?a - item ?b - item))
  ; place-on (skill: place)
  (:action place-on
    :parameters (?a - portable ?b - item ?p - place)
    :precondition (and (pairs ?a ?b) (holding robot ?a) (located ?b ?p) (at robot ?p))
    :effect (and (paired ?a ?b) (located ?a ?p) (hand-free robot) (not (holding robot ?a)))))
